# Loader 'synthetic' (no external dependencies, always built).
add_library(vl3_loader_synthetic STATIC synthetic_loader.cpp)
target_link_libraries(vl3_loader_synthetic PUBLIC vl3_loader_common)
vl3_target_warnings(vl3_loader_synthetic)
vl3_add_component(KIND Loader NAME synthetic FUNCTION registerSyntheticLoader LIBRARY vl3_loader_synthetic OPTION "" ENABLED ON)
