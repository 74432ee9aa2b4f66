# Loader 'nrrd' (no external dependencies, always built).
add_library(vl3_loader_nrrd STATIC nrrd_loader.cpp)
target_link_libraries(vl3_loader_nrrd PUBLIC vl3_loader_common)
vl3_target_warnings(vl3_loader_nrrd)
vl3_add_component(KIND Loader NAME nrrd FUNCTION registerNrrdLoader LIBRARY vl3_loader_nrrd OPTION "" ENABLED ON TESTS tests/nrrd_test.cpp)
