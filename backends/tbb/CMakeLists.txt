# TBB backend: float ray caster parallel over image tiles, with early ray
# termination and empty-space skipping over macro-cells. Option VL3_BACKEND_TBB.
vl3_component_option(VL3_BACKEND_TBB "CPU ray caster on oneTBB" AUTO)
vl3_component_packages(KIND Backend NAME tbb OPTION VL3_BACKEND_TBB RESULT tbb_usable
                       REASON "oneTBB not found (libtbb-dev)" PACKAGES TBB)
if(NOT tbb_usable)
  return()
endif()
add_library(vl3_backend_tbb STATIC tbb_renderer.cpp simd_layout.cpp simd_march.cpp)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  # Only this file is built for AVX2; it runs after a run-time CPU check (simd_layout.cpp).
  set_source_files_properties(simd_march.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
endif()
target_link_libraries(vl3_backend_tbb PUBLIC vl3_render PRIVATE TBB::tbb)
vl3_target_warnings(vl3_backend_tbb)
vl3_add_component(KIND Backend NAME tbb FUNCTION registerTbbBackend LIBRARY vl3_backend_tbb
                  OPTION VL3_BACKEND_TBB ENABLED ON TESTS tests/tbb_features_test.cpp)
if(VL3_BUILD_TESTS)
  # Its own tests and its conformance instances again on the portable (non-AVX2) path.
  vl3_discover(vl3_backend_tbb_tests LIST vl3_backend_tbb_scalar_TESTS PREFIX "scalar_isa." LABELS conformance
               backend:tbb ENVIRONMENT VL3_TBB_ISA=scalar)
  vl3_conformance_variant(NAME scalar_isa BACKEND tbb ENVIRONMENT VL3_TBB_ISA=scalar)
endif()
