# Benchmarks (Google Benchmark): speed is measured here, never asserted in tests.
find_package(benchmark REQUIRED)
add_executable(vl3_bench_render bench_render.cpp)
target_link_libraries(vl3_bench_render PRIVATE vl3_all vl3_pipeline benchmark::benchmark)
vl3_target_warnings(vl3_bench_render RELAXED)

if(VL3_HAVE_MPI)
  add_executable(vl3_bench_composite bench_composite.cpp)
  target_link_libraries(vl3_bench_composite PRIVATE vl3_all vl3_comm_mpi)
  vl3_target_warnings(vl3_bench_composite RELAXED)
endif()

# vl3 serve under an orbiting client (docs/streaming.md): the test client drives the real server.
if(TARGET vl3_serve_test_client)
  add_executable(vl3_bench_serve bench_serve.cpp)
  target_link_libraries(vl3_bench_serve PRIVATE vl3_serve_test_client)
  add_dependencies(vl3_bench_serve vl3)
  vl3_target_warnings(vl3_bench_serve RELAXED)
endif()
