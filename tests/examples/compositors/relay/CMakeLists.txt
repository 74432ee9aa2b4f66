# Example compositor 'relay', built with VL3_EXAMPLE_COMPONENTS (the minimal preset): a test-sized
# component that proves one folder is enough. Nothing outside this folder names it.
vl3_component_settings(FUNCTION declareRelaySettings SOURCE settings.cpp)
add_library(vl3_compositor_relay STATIC relay.cpp)
target_link_libraries(vl3_compositor_relay PUBLIC vl3_compositor_common)
vl3_target_warnings(vl3_compositor_relay)
vl3_add_component(KIND Compositor NAME relay FUNCTION registerRelay LIBRARY vl3_compositor_relay OPTION "" ENABLED ON
                  TESTS tests/relay_test.cpp)
