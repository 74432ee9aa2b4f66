# The loaders' toolkit: array decoding, raw layouts read by region, the sparse-loader base,
# AMR hierarchies as fields, and the synthetic volumes.
add_library(vl3_loader_common STATIC
  src/amr.cpp src/array_decoding.cpp src/raw_layout.cpp src/sparse_loader.cpp src/synthetic.cpp)
target_include_directories(vl3_loader_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vl3_loader_common PUBLIC vl3_core)
vl3_target_warnings(vl3_loader_common)

# Start tags of small XML index files (expat), for the loaders that read them (.vthb, .vvd);
# built only for a loader that links it.
find_package(EXPAT QUIET)
if(EXPAT_FOUND)
  add_library(vl3_loader_xml STATIC EXCLUDE_FROM_ALL src/xml_elements.cpp)
  target_link_libraries(vl3_loader_xml PUBLIC vl3_loader_common PRIVATE EXPAT::EXPAT)
  vl3_target_warnings(vl3_loader_xml)
endif()
