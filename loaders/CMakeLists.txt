# One folder per file format; each registers one Loader. common/ is the toolkit they share.
add_subdirectory(common)
foreach(loader raw nrrd metaimage vtk_legacy vti vthb dicom openvdb amrex synthetic)
  add_subdirectory(${loader})
endforeach()
