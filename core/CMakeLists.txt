# vl3 core library: data model, interfaces, registry, timing, pipeline.
# Everything else links it; it depends only on header-only and Debian libraries.
add_library(vl3_core STATIC
  src/array_decoding.cpp src/blend_engine.cpp src/bricks.cpp src/camera.cpp src/compositor.cpp src/decomposition.cpp src/distributed.cpp src/effects.cpp src/in_process_communicator.cpp src/image.cpp src/io.cpp src/loader.cpp src/macro_cells.cpp src/model.cpp src/model_calibration.cpp src/model_geometry.cpp src/pipeline.cpp src/renderer.cpp
  src/sampling.cpp src/scene.cpp src/sparse_field.cpp src/amr.cpp src/synthetic.cpp src/timing.cpp
  src/transfer_function.cpp src/volume.cpp src/voxel_type.cpp)
add_library(vl3::core ALIAS vl3_core)
target_include_directories(vl3_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vl3_core PUBLIC glm::glm nlohmann_json::nlohmann_json Threads::Threads PRIVATE PNG::PNG ZLIB::ZLIB)
# One sample lattice for every backend: no FMA contraction that would move samples.
target_compile_options(vl3_core PUBLIC -ffp-contract=off)
vl3_target_warnings(vl3_core)
