# vl3 pipeline: scene files and the frame loops that drive loaders, backends and compositors
# through the registries (single process and one rank per block).
add_library(vl3_pipeline STATIC src/distributed.cpp src/frame_loop.cpp src/pipeline.cpp src/scene.cpp src/scene_effects.cpp
            src/scene_settings.cpp)
add_library(vl3::pipeline ALIAS vl3_pipeline)
target_include_directories(vl3_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vl3_pipeline PUBLIC vl3_render)
vl3_target_warnings(vl3_pipeline)
