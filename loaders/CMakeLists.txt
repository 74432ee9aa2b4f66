# One folder per file format; each registers one Loader.
foreach(loader raw nrrd metaimage synthetic)
  add_subdirectory(${loader})
endforeach()
