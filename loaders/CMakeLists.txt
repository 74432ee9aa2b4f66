# One folder per file format; each registers one Loader. common/ is the toolkit they share.
# Listed, unlike backends and compositors: a path goes to the first loader in this order that
# claims it, so the order is a choice.
add_subdirectory(common)
foreach(loader raw nrrd metaimage qvis voreen vtk_legacy vti vthb dicom openvdb amrex synthetic)
  add_subdirectory(${loader})
endforeach()
