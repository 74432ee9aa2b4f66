# Benchmarks (Google Benchmark): speed is measured here, never asserted in tests.
find_package(benchmark REQUIRED)
add_executable(vl3_bench_render bench_render.cpp)
target_link_libraries(vl3_bench_render PRIVATE vl3_all vl3_pipeline benchmark::benchmark)
vl3_target_warnings(vl3_bench_render RELAXED)
add_executable(vl3_bench_wire bench_wire.cpp)
target_link_libraries(vl3_bench_wire PRIVATE vl3_core benchmark::benchmark)
vl3_target_warnings(vl3_bench_wire RELAXED)

if(VL3_HAVE_MPI)
  add_executable(vl3_bench_composite bench_composite.cpp)
  target_link_libraries(vl3_bench_composite PRIVATE vl3_all vl3_comm_mpi)
  vl3_target_warnings(vl3_bench_composite RELAXED)
  add_executable(vl3_bench_sendrecv bench_sendrecv.cpp)
  target_link_libraries(vl3_bench_sendrecv PRIVATE vl3_comm_mpi)
  vl3_target_warnings(vl3_bench_sendrecv RELAXED)
  add_executable(vl3_bench_shared_window bench_shared_window.cpp)
  target_link_libraries(vl3_bench_shared_window PRIVATE vl3_comm_mpi)
  vl3_target_warnings(vl3_bench_shared_window RELAXED)
endif()

# vl3 serve under an orbiting client (docs/streaming.md): the test client drives the real server.
if(TARGET vl3_serve_test_client)
  add_executable(vl3_bench_serve bench_serve.cpp)
  target_link_libraries(vl3_bench_serve PRIVATE vl3_serve_test_client)
  add_dependencies(vl3_bench_serve vl3)
  vl3_target_warnings(vl3_bench_serve RELAXED)
endif()

# The per-core limits the tbb paths are set against (docs/performance.md): the march's own
# functions, without rays, cells or threads.
if(TARGET vl3_backend_tbb AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_executable(vl3_bench_limits bench_limits.cpp)
  target_include_directories(vl3_bench_limits PRIVATE ${PROJECT_SOURCE_DIR}/backends/tbb)
  target_link_libraries(vl3_bench_limits PRIVATE vl3_backend_tbb benchmark::benchmark)
  vl3_target_warnings(vl3_bench_limits RELAXED)
endif()
