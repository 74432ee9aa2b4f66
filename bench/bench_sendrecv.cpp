// Open MPI's shared memory alone, under mpiexec -n 2: one MPI_Sendrecv of each size each way
// against a memcpy of it, medians of 12 (docs/benchmarks.md: its copy mechanisms compared).
#include <mpi.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <vector>

#include "vl3/timing.hpp"

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size != 2) {
    if (rank == 0) std::fprintf(stderr, "vl3_bench_sendrecv: run it under mpiexec -n 2 (got %d ranks)\n", size);
    MPI_Finalize();
    return 2;
  }
  for (const int mebibytes : {1, 2, 5, 20}) {
    const std::size_t bytes = std::size_t(mebibytes) << 20;
    std::vector<char> out(bytes, 1), in(bytes, 2);
    std::vector<double> exchanges, copies;
    for (int i = 0; i < 12; ++i) {
      MPI_Barrier(MPI_COMM_WORLD);
      double start = MPI_Wtime();
      MPI_Sendrecv(out.data(), static_cast<int>(bytes), MPI_BYTE, 1 - rank, 0, in.data(), static_cast<int>(bytes),
                   MPI_BYTE, 1 - rank, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      exchanges.push_back(MPI_Wtime() - start);
      start = MPI_Wtime();
      std::memcpy(in.data(), out.data(), bytes);
      copies.push_back(MPI_Wtime() - start);
    }
    if (rank == 0)
      std::printf("{\"mebibytes_each_way\": %d, \"median_sendrecv_seconds\": %.6g, \"median_memcpy_seconds\": %.6g}\n",
                  mebibytes, vl3::medianOf(exchanges), vl3::medianOf(copies));
  }
  MPI_Finalize();
  return 0;
}
