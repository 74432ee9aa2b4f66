# TBB backend: float ray caster parallel over image tiles, with early ray
# termination and empty-space skipping over macro-cells. Option VL3_BACKEND_TBB.
vl3_component_option(VL3_BACKEND_TBB "CPU ray caster on oneTBB" AUTO)
vl3_component_packages(KIND Backend NAME tbb OPTION VL3_BACKEND_TBB RESULT tbb_usable
                       REASON "oneTBB not found (libtbb-dev)" PACKAGES TBB)
if(NOT tbb_usable)
  return()
endif()
add_library(vl3_backend_tbb STATIC tbb_renderer.cpp simd_layout.cpp simd_march.cpp simd_march_avx512.cpp)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  # Only these files are built for AVX2 and AVX-512; they run after a run-time CPU check
  # (simd_layout.cpp).
  set_source_files_properties(simd_march.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  # GCC 12's own AVX-512 headers warn (maybe-)uninitialized on their _mm512_undefined_* (GCC bug
  # 105593); the warning is about those headers, not this file.
  set_source_files_properties(simd_march_avx512.cpp PROPERTIES COMPILE_OPTIONS
                              "-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mfma;-Wno-maybe-uninitialized;-Wno-uninitialized")
endif()
target_link_libraries(vl3_backend_tbb PUBLIC vl3_render PRIVATE TBB::tbb)
vl3_target_warnings(vl3_backend_tbb)
vl3_add_component(KIND Backend NAME tbb FUNCTION registerTbbBackend LIBRARY vl3_backend_tbb
                  OPTION VL3_BACKEND_TBB ENABLED ON TESTS tests/tbb_features_test.cpp)
if(VL3_BUILD_TESTS)
  # Its own tests, and its conformance and stability instances, again on each narrower path this
  # machine runs (the default is the widest): scalar always, AVX2 where AVX-512 is the default.
  vl3_discover(vl3_backend_tbb_tests LIST vl3_backend_tbb_scalar_TESTS PREFIX "scalar_isa." LABELS conformance
               backend:tbb ENVIRONMENT VL3_TBB_ISA=scalar)
  vl3_backend_variant(NAME scalar_isa BACKEND tbb ENVIRONMENT VL3_TBB_ISA=scalar)
  set(cpu_flags "")
  if(EXISTS /proc/cpuinfo)
    file(STRINGS /proc/cpuinfo cpu_flags REGEX "^flags" LIMIT_COUNT 1)
  endif()
  if(cpu_flags MATCHES " avx512f " AND cpu_flags MATCHES " avx512bw " AND cpu_flags MATCHES " avx512vl "
     AND cpu_flags MATCHES " avx512dq ")
    vl3_discover(vl3_backend_tbb_tests LIST vl3_backend_tbb_avx2_TESTS PREFIX "avx2_isa." LABELS conformance
                 backend:tbb ENVIRONMENT VL3_TBB_ISA=avx2)
    vl3_backend_variant(NAME avx2_isa BACKEND tbb ENVIRONMENT VL3_TBB_ISA=avx2)
  endif()
endif()
