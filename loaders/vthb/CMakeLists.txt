# Loader 'vthb': VTK overlapping AMR; its .vti pieces are read through the vti loader, so it
# is built when that one is.
if(NOT TARGET vl3_loader_vti)
  vl3_add_component(KIND Loader NAME vthb OPTION VL3_LOADER_VTI ENABLED OFF REASON "needs the vti loader (expat)")
  return()
endif()

add_library(vl3_loader_vthb STATIC vthb_loader.cpp)
target_link_libraries(vl3_loader_vthb PUBLIC vl3_loader_common PRIVATE vl3_loader_vti vl3_loader_xml)
vl3_target_warnings(vl3_loader_vthb)
vl3_add_component(KIND Loader NAME vthb FUNCTION registerVthbLoader LIBRARY vl3_loader_vthb OPTION "" ENABLED ON TESTS tests/vthb_test.cpp)
