# Compositor 'binary-swap' (no dependencies beyond core; always built).
add_library(vl3_compositor_binary_swap STATIC binary_swap.cpp)
target_link_libraries(vl3_compositor_binary_swap PUBLIC vl3_compositor_common)
vl3_target_warnings(vl3_compositor_binary_swap)
vl3_add_component(KIND Compositor NAME binary-swap FUNCTION registerBinarySwap LIBRARY vl3_compositor_binary_swap OPTION "" ENABLED ON)
