# vl3 render: the rules every backend reproduces (the sample lattice and ownedSpan, transfer
# function tables, effects arithmetic, macro-cells, bricks) and what backends share around them.
add_library(vl3_render STATIC
  src/backend_support.cpp src/bricks.cpp src/device_layout.cpp src/effects.cpp src/frame_tables.cpp src/gradients.cpp
  src/macro_cells.cpp src/sampling.cpp src/transfer_function.cpp)
add_library(vl3::render ALIAS vl3_render)
target_include_directories(vl3_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vl3_render PUBLIC vl3_core)
vl3_target_warnings(vl3_render)
