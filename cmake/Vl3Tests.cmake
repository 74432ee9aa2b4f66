# The test helpers, included before the component folders so that each component declares its
# own suites (vl3_add_component TESTS); the shared suites and their support library are in tests/.
find_package(GTest REQUIRED)
include(GoogleTest)
set(VL3_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "The shared real-data folder")
set(VL3_TEST_DATA "${PROJECT_SOURCE_DIR}/tests/data")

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

# vl3_discover_per_backend(target LABELS l1 l2 [OTHER_LABELS l3] [ENVIRONMENT A=1] [SERIAL]): a suite
# parameterised by backend (instances named .../<backend> or .../<backend>_<case>) registered under
# backend:<name> for each compiled backend, with LABELS; its other tests with OTHER_LABELS (or LABELS).
function(vl3_discover_per_backend target)
  cmake_parse_arguments(D "SERIAL" "" "LABELS;OTHER_LABELS;ENVIRONMENT" ${ARGN})
  set(serial "")
  if(D_SERIAL)
    set(serial SERIAL)
  endif()
  get_property(compiled_backends GLOBAL PROPERTY VL3_COMPILED_BACKENDS)
  set(instances "")
  foreach(backend IN LISTS compiled_backends)
    vl3_discover(${target} LIST ${target}_${backend}_TESTS FILTER "*/${backend}:*/${backend}_*"
                 LABELS ${D_LABELS} backend:${backend} ENVIRONMENT ${D_ENVIRONMENT} ${serial})
    list(APPEND instances "*/${backend}" "*/${backend}_*")
  endforeach()
  list(JOIN instances ":" instances)
  if(NOT D_OTHER_LABELS)
    set(D_OTHER_LABELS ${D_LABELS})
  endif()
  vl3_discover(${target} LIST ${target}_TESTS FILTER "*-${instances}" LABELS ${D_OTHER_LABELS}
               ENVIRONMENT ${D_ENVIRONMENT} ${serial})
endfunction()

# vl3_conformance_budget(BACKEND b INTERPOLATION filtered BUDGET maxAbs8 fractionWithin1 psnr): the
# budget a backend's README states for the shared conformance suite where it differs from the
# suite's own, declared from the backend's folder; tests/ writes them into declared_budgets.hpp.
function(vl3_conformance_budget)
  cmake_parse_arguments(B "" "BACKEND;INTERPOLATION" "BUDGET" ${ARGN})
  list(JOIN B_BUDGET ", " numbers)
  set_property(GLOBAL APPEND PROPERTY VL3_CONFORMANCE_BUDGETS
               "{\"${B_BACKEND}\", \"${B_INTERPOLATION}\", {${numbers}}}")
endfunction()

# vl3_backend_variant(NAME n BACKEND b ENVIRONMENT A=1): the shared conformance and stability
# suites' instances of backend b once more, prefixed "n.", with that environment (tbb's paths).
function(vl3_backend_variant)
  cmake_parse_arguments(V "" "NAME;BACKEND" "ENVIRONMENT" ${ARGN})
  set_property(GLOBAL APPEND PROPERTY VL3_BACKEND_VARIANTS ${V_NAME})
  set_property(GLOBAL PROPERTY VL3_BACKEND_VARIANT_${V_NAME}_BACKEND ${V_BACKEND})
  set_property(GLOBAL PROPERTY VL3_BACKEND_VARIANT_${V_NAME}_ENVIRONMENT ${V_ENVIRONMENT})
endfunction()
