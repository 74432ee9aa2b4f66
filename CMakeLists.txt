# vl3: portable parallel volume renderer with a performance model.
# Top-level build: one library per layer, one folder per component, the app, tests and benchmarks.
cmake_minimum_required(VERSION 3.25)
project(vl3 VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VL3_WERROR "Treat warnings in vl3's own targets as errors" OFF)
option(VL3_BUILD_TESTS "Build the GoogleTest suites" ON)
option(VL3_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(VL3_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VL3_FUZZ "Build the libFuzzer targets in fuzz/ (clang; implies the sanitizers)" OFF)
option(VL3_EXAMPLE_COMPONENTS "Build the test-sized example components in tests/examples/ (the minimal preset does)"
       OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(Vl3Components)
include(EmbedText)

find_package(glm REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)

if(VL3_SANITIZE OR VL3_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(VL3_FUZZ)
  # Coverage for libFuzzer everywhere; undefined behaviour stops the run instead of a warning.
  add_compile_options(-fsanitize=fuzzer-no-link -fno-sanitize-recover=undefined)
endif()

if(VL3_BUILD_TESTS)
  enable_testing()
  include(Vl3Tests)
endif()

# The layers, lowest first (docs/architecture.md): each folder is one library that links only
# the layers below it, so an include against the direction does not compile.
add_subdirectory(core)
add_subdirectory(render)
add_subdirectory(comm)
add_subdirectory(loaders)
add_subdirectory(compositors)
add_subdirectory(backends)
add_subdirectory(pipeline)
add_subdirectory(model)
vl3_generate_registration()
add_subdirectory(serve)
add_subdirectory(apps/vl3)

if(VL3_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(VL3_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(VL3_FUZZ)
  add_subdirectory(fuzz)
endif()

vl3_print_summary()
