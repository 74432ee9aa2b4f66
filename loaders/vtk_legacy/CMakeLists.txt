# Loader 'vtk' (legacy .vtk STRUCTURED_POINTS; no external dependencies, always built).
add_library(vl3_loader_vtk_legacy STATIC vtk_legacy_loader.cpp)
target_link_libraries(vl3_loader_vtk_legacy PUBLIC vl3_loader_common)
vl3_target_warnings(vl3_loader_vtk_legacy)
vl3_add_component(KIND Loader NAME vtk FUNCTION registerVtkLegacyLoader LIBRARY vl3_loader_vtk_legacy OPTION ""
                  ENABLED ON TESTS tests/vtk_legacy_test.cpp)
