# Loader 'amrex': AMReX/BoxLib plotfiles (no external dependencies, always built).
add_library(vl3_loader_amrex STATIC amrex_loader.cpp)
target_link_libraries(vl3_loader_amrex PUBLIC vl3_loader_common)
vl3_target_warnings(vl3_loader_amrex)
vl3_add_component(KIND Loader NAME amrex FUNCTION registerAmrexLoader LIBRARY vl3_loader_amrex OPTION "" ENABLED ON TESTS tests/amrex_test.cpp)
