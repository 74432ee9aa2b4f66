# Reference backend: serial, double precision, always built; the oracle for every other backend.
add_library(vl3_backend_reference STATIC reference_renderer.cpp)
target_link_libraries(vl3_backend_reference PUBLIC vl3_render)
target_include_directories(vl3_backend_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
vl3_target_warnings(vl3_backend_reference)
vl3_add_component(KIND Backend NAME reference FUNCTION registerReferenceBackend
                  LIBRARY vl3_backend_reference OPTION "" ENABLED ON)
