# Loader 'raw' (no external dependencies, always built).
add_library(vl3_loader_raw STATIC raw_loader.cpp)
target_link_libraries(vl3_loader_raw PUBLIC vl3_loader_common)
vl3_target_warnings(vl3_loader_raw)
vl3_add_component(KIND Loader NAME raw FUNCTION registerRawLoader LIBRARY vl3_loader_raw OPTION "" ENABLED ON TESTS tests/raw_test.cpp)
