# Row regions, their wire format (raw or run-length encoded) and the radix-k exchange.
add_library(vl3_compositor_common STATIC regions.cpp radix_exchange.cpp)
target_include_directories(vl3_compositor_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vl3_compositor_common PUBLIC vl3_core)
vl3_target_warnings(vl3_compositor_common)
