# GoogleTest suites: each TEST is its own CTest entry (gtest_discover_tests), labelled
# unit, analytic, conformance, loader, cli, slow and backend:<name>.
find_package(GTest REQUIRED)
include(GoogleTest)

set(VL3_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "The shared real-data folder")
set(VL3_TEST_DATA "${CMAKE_CURRENT_SOURCE_DIR}/data")

add_library(vl3_test_support STATIC support/test_support.cpp)
target_include_directories(vl3_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(vl3_test_support PUBLIC vl3_all vl3_model vl3_comm GTest::gtest)
target_compile_definitions(vl3_test_support PUBLIC VL3_SHARED_DATA="${VL3_SHARED_DATA}"
                           VL3_TEST_DATA="${VL3_TEST_DATA}" VL3_BINARY="$<TARGET_FILE:vl3>")
vl3_target_warnings(vl3_test_support RELAXED)

# vl3_discover(target LIST var LABELS l1 l2 [PREFIX p] [FILTER gtest-filter] [ENVIRONMENT A=1 B=2] [SERIAL]): every
# TEST of the target becomes a CTest entry (SERIAL: run alone, for tests that need most of the memory). Labels,
# environment and SERIAL are set from an include file of ours, since gtest_discover_tests(PROPERTIES) splits
# list values into separate words.
function(vl3_discover target)
  cmake_parse_arguments(D "SERIAL" "LIST;PREFIX;FILTER" "LABELS;ENVIRONMENT" ${ARGN})
  if(NOT D_FILTER)
    set(D_FILTER "*")
  endif()
  gtest_discover_tests(${target} TEST_LIST ${D_LIST} TEST_PREFIX "${D_PREFIX}" TEST_FILTER "${D_FILTER}"
                       DISCOVERY_TIMEOUT 60)
  set(script "${CMAKE_CURRENT_BINARY_DIR}/${D_LIST}_properties.cmake")
  set(text "if(${D_LIST})\n  set_tests_properties(\${${D_LIST}} PROPERTIES LABELS \"${D_LABELS}\")\n")
  if(D_ENVIRONMENT)
    string(APPEND text "  set_tests_properties(\${${D_LIST}} PROPERTIES ENVIRONMENT \"${D_ENVIRONMENT}\")\n")
  endif()
  if(D_SERIAL)
    string(APPEND text "  set_tests_properties(\${${D_LIST}} PROPERTIES RUN_SERIAL TRUE)\n")
  endif()
  string(APPEND text "endif()\n")
  file(WRITE "${script}" "${text}")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
endfunction()

# vl3_add_test_suite(name LABELS l1 l2 SOURCES a.cpp b.cpp [SERIAL] [ENVIRONMENT A=1])
function(vl3_add_test_suite name)
  cmake_parse_arguments(T "SERIAL" "" "LABELS;SOURCES;ENVIRONMENT" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE vl3_test_support GTest::gtest_main)
  vl3_target_warnings(${name} RELAXED)
  set(serial "")
  if(T_SERIAL)
    set(serial SERIAL)
  endif()
  vl3_discover(${name} LIST ${name}_TESTS LABELS ${T_LABELS} ENVIRONMENT ${T_ENVIRONMENT} ${serial})
endfunction()

vl3_add_test_suite(vl3_unit_tests LABELS unit SOURCES
  unit/decomposition_test.cpp unit/sampling_test.cpp unit/transfer_function_test.cpp unit/image_test.cpp
  unit/registry_test.cpp unit/scene_test.cpp unit/volume_test.cpp unit/model_test.cpp unit/timing_test.cpp)
vl3_add_test_suite(vl3_analytic_tests LABELS "analytic;backend:reference" SOURCES analytic/analytic_test.cpp analytic/effects_test.cpp)
vl3_add_test_suite(vl3_conformance_tests LABELS "conformance;backend:tbb;backend:opencl;backend:glsl;backend:reference" SOURCES
  conformance/conformance_test.cpp conformance/decomposition_invariance_test.cpp conformance/nonfinite_test.cpp
  conformance/tbb_features_test.cpp conformance/opencl_test.cpp conformance/sparse_test.cpp conformance/amr_test.cpp
  conformance/effects_test.cpp)
# The TBB backend's tests again on its portable (non-AVX2) path.
vl3_discover(vl3_conformance_tests LIST vl3_conformance_scalar_TESTS PREFIX "scalar_isa."
             FILTER "*tbb*:*Tbb*:NonFinite.*"
             LABELS conformance backend:tbb ENVIRONMENT VL3_TBB_ISA=scalar)
# The glsl backend's own tests reach into its folder (context providers, blend engine).
if(TARGET vl3_backend_glsl)
  vl3_add_test_suite(vl3_glsl_tests LABELS "conformance;backend:glsl" SOURCES conformance/glsl_test.cpp)
  target_link_libraries(vl3_glsl_tests PRIVATE vl3_backend_glsl)
  add_dependencies(vl3_glsl_tests vl3)
endif()
vl3_add_test_suite(vl3_loader_tests LABELS loader SOURCES loaders/real_files_test.cpp loaders/bad_input_test.cpp
  loaders/voxel_types_test.cpp loaders/region_test.cpp loaders/loader_fixtures.cpp loaders/vtk_legacy_test.cpp
  loaders/vti_test.cpp loaders/nrrd_test.cpp loaders/malformed_test.cpp loaders/amr_files_test.cpp)
target_link_libraries(vl3_loader_tests PRIVATE ZLIB::ZLIB)
if(TARGET vl3_loader_openvdb)
  target_sources(vl3_loader_tests PRIVATE loaders/openvdb_test.cpp)
endif()
# DICOM series are written with DCMTK in the test, so that sorting, byte orders and refusals are checked.
if(TARGET vl3_loader_dicom)
  target_sources(vl3_loader_tests PRIVATE loaders/dicom_test.cpp)
  find_package(DCMTK REQUIRED)
  target_link_libraries(vl3_loader_tests PRIVATE DCMTK::dcmdata DCMTK::oflog)
endif()
vl3_add_test_suite(vl3_stability_tests LABELS "stability;backend:tbb;backend:opencl;backend:glsl;backend:reference;compositing"
  SOURCES stability/stability_test.cpp)
vl3_add_test_suite(vl3_compositing_tests LABELS "compositing;backend:tbb" SOURCES compositing/compositing_test.cpp)
vl3_add_test_suite(vl3_cli_tests LABELS cli SOURCES cli/cli_test.cpp)
add_dependencies(vl3_cli_tests vl3)
vl3_add_test_suite(vl3_model_cli_tests LABELS "cli;model" SOURCES cli/model_cli_test.cpp)
add_dependencies(vl3_model_cli_tests vl3)
# The 2^31-voxel volume (5 GB) and the 16384^2 image (up to 12 GiB) run alone. Their
# gigabyte buffers take transparent huge pages: with 4 KiB pages, first touch runs at
# 0.3 GB/s on these machines and would be most of the test's time.
set(VL3_HUGE_PAGES "GLIBC_TUNABLES=glibc.malloc.hugetlb=1")
vl3_add_test_suite(vl3_slow_tests LABELS "slow;stability;backend:tbb;backend:opencl;backend:glsl;backend:reference" SOURCES
  stability/large_volume_test.cpp SERIAL ENVIRONMENT ${VL3_HUGE_PAGES})
vl3_add_test_suite(vl3_large_image_tests LABELS "slow;stability;compositing" SOURCES stability/large_image_test.cpp SERIAL
  ENVIRONMENT ${VL3_HUGE_PAGES})
# Peak memory of the vl3 binary on 125 MiB files (label loader and slow).
vl3_add_test_suite(vl3_loader_memory_tests LABELS "loader;slow" SOURCES loaders/bounded_memory_test.cpp
  loaders/loader_fixtures.cpp)
target_link_libraries(vl3_loader_memory_tests PRIVATE ZLIB::ZLIB)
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
