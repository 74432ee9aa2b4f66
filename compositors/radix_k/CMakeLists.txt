# Compositor 'radix-k' (no dependencies beyond core; always built).
add_library(vl3_compositor_radix_k STATIC radix_k.cpp)
target_link_libraries(vl3_compositor_radix_k PUBLIC vl3_compositor_common)
vl3_target_warnings(vl3_compositor_radix_k)
vl3_add_component(KIND Compositor NAME radix-k FUNCTION registerRadixK LIBRARY vl3_compositor_radix_k OPTION "" ENABLED ON)
