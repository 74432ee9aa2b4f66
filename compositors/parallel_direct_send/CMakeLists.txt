# Compositor 'parallel-direct-send' (no dependencies beyond core; always built).
vl3_component_exchange(FUNCTION declareParallelDirectSendExchange SOURCE exchange.cpp)
add_library(vl3_compositor_parallel_direct_send STATIC parallel_direct_send.cpp)
target_link_libraries(vl3_compositor_parallel_direct_send PUBLIC vl3_compositor_common)
vl3_target_warnings(vl3_compositor_parallel_direct_send)
vl3_add_component(KIND Compositor NAME parallel-direct-send FUNCTION registerParallelDirectSend LIBRARY vl3_compositor_parallel_direct_send OPTION "" ENABLED ON)
