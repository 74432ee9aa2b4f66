# Loader 'openvdb': OpenVDB .vdb grids through Debian's OpenVDB, kept sparse (docs/sparse.md).
vl3_component_option(VL3_LOADER_OPENVDB "OpenVDB sparse grid loader" AUTO)
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB /usr/lib/cmake/OpenVDB)
vl3_component_packages(KIND Loader NAME openvdb OPTION VL3_LOADER_OPENVDB RESULT openvdb_usable
                       REASON "OpenVDB not found (libopenvdb-dev)" PACKAGES OpenVDB)
if(NOT openvdb_usable)
  return()
endif()
add_library(vl3_loader_openvdb STATIC openvdb_loader.cpp)
target_link_libraries(vl3_loader_openvdb PUBLIC vl3_loader_common PRIVATE OpenVDB::openvdb)
vl3_target_warnings(vl3_loader_openvdb)
vl3_add_component(KIND Loader NAME openvdb FUNCTION registerOpenvdbLoader LIBRARY vl3_loader_openvdb
                  OPTION VL3_LOADER_OPENVDB ENABLED ON TESTS tests/openvdb_test.cpp TEST_LIBRARIES OpenVDB::openvdb)
