# Loader 'qvis' (QVis .dat headers; no external dependencies, always built).
add_library(vl3_loader_qvis STATIC qvis_loader.cpp)
target_link_libraries(vl3_loader_qvis PUBLIC vl3_loader_common)
vl3_target_warnings(vl3_loader_qvis)
vl3_add_component(KIND Loader NAME qvis FUNCTION registerQvisLoader LIBRARY vl3_loader_qvis OPTION "" ENABLED ON
                  TESTS tests/qvis_test.cpp)
