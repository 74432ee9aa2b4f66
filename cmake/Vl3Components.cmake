# Helpers shared by every component folder: warnings, the OFF|AUTO|ON options,
# and the generated registerAll() that registers exactly the enabled components.
set_property(GLOBAL PROPERTY VL3_REGISTRATION_CALLS "")
set_property(GLOBAL PROPERTY VL3_REGISTRATION_DECLS "")
set_property(GLOBAL PROPERTY VL3_COMPONENT_LIBS "")
set_property(GLOBAL PROPERTY VL3_SUMMARY "")

function(vl3_target_warnings target)
  cmake_parse_arguments(W "RELAXED" "" "" ${ARGN})
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
  if(NOT W_RELAXED)  # tests skip -Wconversion: index-to-double arithmetic is their daily bread
    target_compile_options(${target} PRIVATE -Wconversion -Wno-sign-conversion)
  endif()
  if(VL3_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# vl3_component_option(<VAR> <doc> <default>) declares an OFF|AUTO|ON option.
function(vl3_component_option var doc default)
  set(${var} ${default} CACHE STRING "${doc} (OFF|AUTO|ON)")
  set_property(CACHE ${var} PROPERTY STRINGS OFF AUTO ON)
endfunction()

# vl3_add_component(KIND kind NAME name FUNCTION fn LIBRARY lib OPTION opt ENABLED bool [REASON text]
#                   [TESTS source...] [TEST_LIBRARIES lib...] [TEST_LABELS label...])
# Records the component for the generated registerAll() and the configure summary. TESTS are the
# component's own suites, built from its folder into <lib>_tests and labelled with the kind's
# suite label (backend: conformance, loader: loader, compositor: compositing), TEST_LABELS, and
# exactly one component label, <kind>:<name> (ctest -L backend:opencl runs OpenCL's alone).
function(vl3_add_component)
  cmake_parse_arguments(C "" "KIND;NAME;FUNCTION;LIBRARY;OPTION;ENABLED;REASON" "TESTS;TEST_LIBRARIES;TEST_LABELS"
                        ${ARGN})
  string(TOLOWER "${C_KIND}" member)
  if(C_ENABLED)
    string(TOUPPER "${C_KIND}" kind)
    set_property(GLOBAL APPEND PROPERTY VL3_COMPILED_${kind}S ${C_NAME})
    if(C_TESTS AND VL3_BUILD_TESTS)
      set(suite_label_Backend conformance)
      set(suite_label_Loader loader)
      set(suite_label_Compositor compositing)
      vl3_add_test_suite(${C_LIBRARY}_tests LABELS ${suite_label_${C_KIND}} ${C_TEST_LABELS} "${member}:${C_NAME}"
                         SOURCES ${C_TESTS})
      target_link_libraries(${C_LIBRARY}_tests PRIVATE ${C_LIBRARY} ${C_TEST_LIBRARIES})
      add_dependencies(${C_LIBRARY}_tests vl3)  # suites may run the command as users do
    endif()
    set_property(GLOBAL APPEND PROPERTY VL3_REGISTRATION_DECLS
      "void ${C_FUNCTION}(${C_KIND}Registry& registry)\;")
    set_property(GLOBAL APPEND PROPERTY VL3_REGISTRATION_CALLS
      "  ${C_FUNCTION}(registries.${member}s)\;")
    set_property(GLOBAL APPEND PROPERTY VL3_COMPONENT_LIBS ${C_LIBRARY})
    set_property(GLOBAL APPEND PROPERTY VL3_SUMMARY "${C_KIND} ${C_NAME}: ON")
  else()
    set_property(GLOBAL APPEND PROPERTY VL3_REGISTRATION_CALLS
      "  registries.${member}s.addNotCompiled(\"${C_NAME}\", \"${C_OPTION}\", \"${C_REASON}\")\;")
    set_property(GLOBAL APPEND PROPERTY VL3_SUMMARY "${C_KIND} ${C_NAME}: OFF (${C_REASON})")
  endif()
endfunction()

# vl3_add_component_folders(EXAMPLES kind): adds every folder beside the calling CMakeLists.txt that
# has a CMakeLists.txt of its own, in name order, but common/ (the caller adds what its components
# share first). With VL3_EXAMPLE_COMPONENTS, also the test-sized examples in tests/examples/<kind>/,
# which prove that a component is one folder: nothing outside a component's folder names it.
function(vl3_add_component_folders)
  cmake_parse_arguments(F "" "EXAMPLES" "" ${ARGN})
  file(GLOB folders LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
  list(SORT folders)
  foreach(folder IN LISTS folders)
    if(NOT folder STREQUAL "common" AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/CMakeLists.txt)
      add_subdirectory(${folder})
    endif()
  endforeach()
  if(VL3_EXAMPLE_COMPONENTS AND F_EXAMPLES)
    set(examples ${PROJECT_SOURCE_DIR}/tests/examples/${F_EXAMPLES})
    file(GLOB folders LIST_DIRECTORIES true RELATIVE ${examples} ${examples}/*)
    list(SORT folders)
    foreach(folder IN LISTS folders)
      if(EXISTS ${examples}/${folder}/CMakeLists.txt)
        add_subdirectory(${examples}/${folder} ${CMAKE_CURRENT_BINARY_DIR}/examples/${folder})
      endif()
    endforeach()
  endif()
endfunction()

# vl3_component_settings(FUNCTION fn SOURCE file): the component's own settings (flags and scene
# keys), declared by `void fn(SettingSpecs&)` in `file`, which needs core alone. Called before the
# component's option decides whether it is built, so a component left out still declares them.
function(vl3_component_settings)
  cmake_parse_arguments(S "" "FUNCTION;SOURCE" "" ${ARGN})
  vl3_component_declaration(${S_FUNCTION} ${S_SOURCE} SettingSpecs settings)
endfunction()

# vl3_component_exchange(FUNCTION fn SOURCE file): a compositor's exchange as the performance
# model costs it, declared by `void fn(ExchangeShapes&)` in `file` (core alone), compiled in or not.
function(vl3_component_exchange)
  cmake_parse_arguments(S "" "FUNCTION;SOURCE" "" ${ARGN})
  vl3_component_declaration(${S_FUNCTION} ${S_SOURCE} ExchangeShapes exchanges)
endfunction()

# A declaring function the generated registerAll() calls with one member of the registries.
function(vl3_component_declaration function source type member)
  set_property(GLOBAL APPEND PROPERTY VL3_DECLARATION_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${source})
  set_property(GLOBAL APPEND PROPERTY VL3_REGISTRATION_DECLS "void ${function}(${type}& ${member})\;")
  set_property(GLOBAL APPEND PROPERTY VL3_REGISTRATION_CALLS "  ${function}(registries.${member})\;")
endfunction()

# vl3_component_packages(KIND kind NAME name OPTION opt RESULT var REASON text PACKAGES p...)
# Finds the packages a component needs (REQUIRED when its option is ON). When the option
# is OFF or a package is missing, records the component as not compiled and sets var FALSE.
macro(vl3_component_packages)
  cmake_parse_arguments(P "" "KIND;NAME;OPTION;RESULT;REASON" "PACKAGES" ${ARGN})
  set(${P_RESULT} TRUE)
  if(${P_OPTION} STREQUAL "OFF")
    vl3_add_component(KIND ${P_KIND} NAME ${P_NAME} OPTION ${P_OPTION} ENABLED OFF REASON "${P_OPTION}=OFF")
    set(${P_RESULT} FALSE)
  else()
    foreach(package IN ITEMS ${P_PACKAGES})
      if(${P_OPTION} STREQUAL "ON")
        find_package(${package} REQUIRED)
      else()
        find_package(${package} QUIET)
      endif()
      if(NOT ${package}_FOUND AND ${P_RESULT})
        vl3_add_component(KIND ${P_KIND} NAME ${P_NAME} OPTION ${P_OPTION} ENABLED OFF REASON "${P_REASON}")
        set(${P_RESULT} FALSE)
      endif()
    endforeach()
  endif()
endmacro()

function(vl3_generate_registration)
  get_property(decls GLOBAL PROPERTY VL3_REGISTRATION_DECLS)
  get_property(calls GLOBAL PROPERTY VL3_REGISTRATION_CALLS)
  get_property(libs GLOBAL PROPERTY VL3_COMPONENT_LIBS)
  list(JOIN decls "\n" VL3_DECLS)
  list(JOIN calls "\n" VL3_CALLS)
  configure_file(${PROJECT_SOURCE_DIR}/cmake/register_all.cpp.in
                 ${PROJECT_BINARY_DIR}/generated/register_all.cpp @ONLY)
  get_property(declarations GLOBAL PROPERTY VL3_DECLARATION_SOURCES)
  add_library(vl3_all STATIC ${PROJECT_BINARY_DIR}/generated/register_all.cpp ${declarations})
  target_link_libraries(vl3_all PUBLIC vl3_core ${libs})
  add_library(vl3::all ALIAS vl3_all)
endfunction()

function(vl3_print_summary)
  get_property(summary GLOBAL PROPERTY VL3_SUMMARY)
  message(STATUS "vl3 configuration (${CMAKE_BUILD_TYPE}):")
  foreach(line IN LISTS summary)
    message(STATUS "  ${line}")
  endforeach()
  message(STATUS "  tests: ${VL3_BUILD_TESTS}  benchmarks: ${VL3_BUILD_BENCH}  werror: ${VL3_WERROR}  sanitizers: ${VL3_SANITIZE}")
endfunction()
