# Compositor 'serial-direct-send' (no dependencies beyond core; always built).
vl3_component_exchange(FUNCTION declareSerialDirectSendExchange SOURCE exchange.cpp)
add_library(vl3_compositor_serial_direct_send STATIC serial_direct_send.cpp)
target_link_libraries(vl3_compositor_serial_direct_send PUBLIC vl3_compositor_common)
vl3_target_warnings(vl3_compositor_serial_direct_send)
vl3_add_component(KIND Compositor NAME serial-direct-send FUNCTION registerSerialDirectSend LIBRARY vl3_compositor_serial_direct_send OPTION "" ENABLED ON)
