# One folder per file format; each registers one Loader.
foreach(loader raw nrrd metaimage vtk_legacy vti vthb dicom openvdb amrex synthetic)
  add_subdirectory(${loader})
endforeach()
