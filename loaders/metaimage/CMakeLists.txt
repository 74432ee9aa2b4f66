# Loader 'metaimage' (no external dependencies, always built).
add_library(vl3_loader_metaimage STATIC metaimage_loader.cpp)
target_link_libraries(vl3_loader_metaimage PUBLIC vl3_loader_common)
vl3_target_warnings(vl3_loader_metaimage)
vl3_add_component(KIND Loader NAME metaimage FUNCTION registerMetaImageLoader LIBRARY vl3_loader_metaimage OPTION "" ENABLED ON)
