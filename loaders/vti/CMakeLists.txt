# Loader 'vti' (VTK XML ImageData), parsed with Debian's expat; zlib for compressed arrays.
vl3_component_option(VL3_LOADER_VTI "VTK XML ImageData loader" AUTO)
vl3_component_packages(KIND Loader NAME vti OPTION VL3_LOADER_VTI RESULT vti_usable REASON "expat not found (libexpat1-dev)"
                       PACKAGES EXPAT)
if(NOT vti_usable)
  return()
endif()
add_library(vl3_loader_vti STATIC vti_loader.cpp vti_arrays.cpp)
target_link_libraries(vl3_loader_vti PUBLIC vl3_loader_common PRIVATE EXPAT::EXPAT ZLIB::ZLIB)
# vti_file.hpp: the vthb loader reads its pieces through it.
target_include_directories(vl3_loader_vti PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
vl3_target_warnings(vl3_loader_vti)
vl3_add_component(KIND Loader NAME vti FUNCTION registerVtiLoader LIBRARY vl3_loader_vti OPTION VL3_LOADER_VTI
                  ENABLED ON TESTS tests/vti_test.cpp)
