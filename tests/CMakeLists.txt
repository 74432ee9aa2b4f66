# The shared GoogleTest suites: each TEST is its own CTest entry (gtest_discover_tests), labelled
# unit, analytic, conformance, loader, cli, stability, slow, mpi, and backend:<name> or
# compositor:<name> where a test is about one component. A component's own suites are in its
# folder (vl3_add_component TESTS).

add_library(vl3_test_support STATIC support/test_support.cpp support/loader_fixtures.cpp
            support/compositing_fixtures.cpp support/mirror_cases.cpp)
target_include_directories(vl3_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(vl3_test_support PUBLIC vl3_all vl3_model vl3_comm GTest::gtest PRIVATE ZLIB::ZLIB)
target_compile_definitions(vl3_test_support PUBLIC VL3_SHARED_DATA="${VL3_SHARED_DATA}"
                           VL3_TEST_DATA="${VL3_TEST_DATA}" VL3_BINARY="$<TARGET_FILE:vl3>")
vl3_target_warnings(vl3_test_support RELAXED)

vl3_add_test_suite(vl3_unit_tests LABELS unit SOURCES
  unit/decomposition_test.cpp unit/sampling_test.cpp unit/transfer_function_test.cpp unit/image_test.cpp
  unit/registry_test.cpp unit/scene_test.cpp unit/volume_test.cpp unit/model_test.cpp unit/timing_test.cpp)
vl3_add_test_suite(vl3_analytic_tests LABELS "analytic;backend:reference" SOURCES analytic/analytic_test.cpp analytic/effects_test.cpp)
# The conformance suite, shared by every backend: each compiled backend's instances (named
# .../<backend> or .../<backend>_<case>) are registered under backend:<name>, the tests about no
# one backend under conformance alone, and the variants a backend asks for (vl3_conformance_variant)
# again with their environment.
add_executable(vl3_conformance_tests conformance/conformance_test.cpp conformance/decomposition_invariance_test.cpp
  conformance/nonfinite_test.cpp conformance/sparse_test.cpp conformance/amr_test.cpp conformance/effects_test.cpp)
target_link_libraries(vl3_conformance_tests PRIVATE vl3_test_support GTest::gtest_main)
vl3_target_warnings(vl3_conformance_tests RELAXED)
vl3_discover_per_backend(vl3_conformance_tests LABELS conformance)
get_property(variants GLOBAL PROPERTY VL3_CONFORMANCE_VARIANTS)
foreach(variant IN LISTS variants)
  get_property(backend GLOBAL PROPERTY VL3_CONFORMANCE_VARIANT_${variant}_BACKEND)
  get_property(environment GLOBAL PROPERTY VL3_CONFORMANCE_VARIANT_${variant}_ENVIRONMENT)
  vl3_discover(vl3_conformance_tests LIST vl3_conformance_${variant}_TESTS PREFIX "${variant}."
               FILTER "*/${backend}:*/${backend}_*" LABELS conformance backend:${backend} ENVIRONMENT ${environment})
endforeach()
vl3_add_test_suite(vl3_loader_tests LABELS loader SOURCES loaders/real_files_test.cpp loaders/bad_input_test.cpp
  loaders/voxel_types_test.cpp loaders/region_test.cpp loaders/malformed_test.cpp loaders/amr_formats_test.cpp)
# The hard cases, per compiled backend (backend:<name>), and those of the compositors.
add_executable(vl3_stability_tests stability/stability_test.cpp)
target_link_libraries(vl3_stability_tests PRIVATE vl3_test_support GTest::gtest_main)
vl3_target_warnings(vl3_stability_tests RELAXED)
vl3_discover_per_backend(vl3_stability_tests LABELS stability OTHER_LABELS stability compositing)
# Every compositor against the single-rank render: each compiled one's instances under
# compositor:<name>.
add_executable(vl3_compositing_tests compositing/compositing_test.cpp)
target_link_libraries(vl3_compositing_tests PRIVATE vl3_test_support GTest::gtest_main)
vl3_target_warnings(vl3_compositing_tests RELAXED)
get_property(compiled_compositors GLOBAL PROPERTY VL3_COMPILED_COMPOSITORS)
foreach(compositor IN LISTS compiled_compositors)
  string(REPLACE "-" "_" instance "${compositor}")
  vl3_discover(vl3_compositing_tests LIST vl3_compositing_${instance}_TESTS FILTER "*/${instance}"
               LABELS compositing compositor:${compositor})
endforeach()
vl3_add_test_suite(vl3_cli_tests LABELS cli SOURCES cli/cli_test.cpp)
add_dependencies(vl3_cli_tests vl3)
vl3_add_test_suite(vl3_model_cli_tests LABELS "cli;model" SOURCES cli/model_cli_test.cpp)
add_dependencies(vl3_model_cli_tests vl3)
# The 2^31-voxel volume (5 GB) and the 16384^2 image (up to 12 GiB) run alone. Their
# gigabyte buffers take transparent huge pages: with 4 KiB pages, first touch runs at
# 0.3 GB/s on these machines and would be most of the test's time.
set(VL3_HUGE_PAGES "GLIBC_TUNABLES=glibc.malloc.hugetlb=1")
add_executable(vl3_slow_tests stability/large_volume_test.cpp)
target_link_libraries(vl3_slow_tests PRIVATE vl3_test_support GTest::gtest_main)
vl3_target_warnings(vl3_slow_tests RELAXED)
vl3_discover_per_backend(vl3_slow_tests LABELS slow stability SERIAL ENVIRONMENT ${VL3_HUGE_PAGES})
vl3_add_test_suite(vl3_large_image_tests LABELS "slow;stability;compositing" SOURCES stability/large_image_test.cpp SERIAL
  ENVIRONMENT ${VL3_HUGE_PAGES})
# Peak memory of the vl3 binary on 125 MiB files (label loader and slow).
vl3_add_test_suite(vl3_loader_memory_tests LABELS "loader;slow" SOURCES loaders/bounded_memory_test.cpp)
add_dependencies(vl3_loader_memory_tests vl3)

# Under mpiexec (label mpi): compositors over real MPI for several rank counts, and the
# CLI as users run it. The flags Open MPI needs as root and when oversubscribing are here.
if(VL3_HAVE_MPI)
  set(VL3_MPI_TEST_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  if(VL3_SANITIZE)
    # Open MPI's plugins leak at MPI_Finalize; address and UB checks stay on.
    list(APPEND VL3_MPI_TEST_ENV "ASAN_OPTIONS=detect_leaks=0")
  endif()
  add_executable(vl3_mpi_compositing_tests mpi/mpi_compositing_test.cpp)
  target_link_libraries(vl3_mpi_compositing_tests PRIVATE vl3_test_support vl3_comm_mpi GTest::gtest)
  vl3_target_warnings(vl3_mpi_compositing_tests RELAXED)
  foreach(ranks 1 2 3 4 8)
    add_test(NAME mpi.compositing.ranks_${ranks}
             COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe -n ${ranks} $<TARGET_FILE:vl3_mpi_compositing_tests>)
    set_tests_properties(mpi.compositing.ranks_${ranks} PROPERTIES LABELS "mpi;compositing" TIMEOUT 300
                         ENVIRONMENT "${VL3_MPI_TEST_ENV}")
  endforeach()
  add_executable(vl3_mpi_cli_tests mpi/mpi_cli_test.cpp)
  target_link_libraries(vl3_mpi_cli_tests PRIVATE vl3_test_support GTest::gtest_main)
  vl3_target_warnings(vl3_mpi_cli_tests RELAXED)
  vl3_discover(vl3_mpi_cli_tests LIST vl3_mpi_cli_TESTS LABELS mpi cli ENVIRONMENT ${VL3_MPI_TEST_ENV})
  target_compile_definitions(vl3_mpi_cli_tests PRIVATE VL3_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  add_dependencies(vl3_mpi_cli_tests vl3)
endif()
