# vl3 core: the contracts and data model every layer above builds on (Renderer, Compositor,
# Loader, Communicator, Registry, Volume and SparseField, Image, Camera, timing, parsers).
add_library(vl3_core STATIC
  src/blend_engine.cpp src/camera.cpp src/compositor.cpp src/decomposition.cpp src/exchange_plan.cpp src/image.cpp src/image_pieces.cpp src/io.cpp src/loader.cpp
  src/parse.cpp src/renderer.cpp src/slab_loader.cpp src/sparse_field.cpp src/timing.cpp src/volume.cpp src/voxel_type.cpp
  src/wire.cpp src/wire_simd.cpp)
add_library(vl3::core ALIAS vl3_core)
target_include_directories(vl3_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vl3_core PUBLIC glm::glm nlohmann_json::nlohmann_json Threads::Threads PRIVATE PNG::PNG ZLIB::ZLIB)
# One sample lattice for every backend: no FMA contraction that would move samples.
target_compile_options(vl3_core PUBLIC -ffp-contract=off)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  # Only this file is built for AVX2 and F16C; it runs after a run-time CPU check.
  set_source_files_properties(src/wire_simd.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mf16c")
endif()
vl3_target_warnings(vl3_core)
