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
