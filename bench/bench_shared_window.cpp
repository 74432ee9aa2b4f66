// Compositing with no messages, under mpiexec on one node: every float32 partial in an MPI-3 shared
// window, each rank blending its strip where they lie into rank 0's frame (docs/benchmarks.md).
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "vl3/image.hpp"
#include "vl3/timing.hpp"

namespace {

// A partial image's worth of semi-transparent pixels, different on every rank.
void render(vl3::Rgba* pixels, std::size_t count, int rank) {
  const float a = 0.2f + 0.05f * static_cast<float>(rank % 8);
  for (std::size_t i = 0; i < count; ++i) pixels[i] = vl3::Rgba(0.5f * a, 0.25f * a, 0.1f * a, a);
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  int nodeSize = 0;
  MPI_Comm_size(node, &nodeSize);
  if (nodeSize != size) {
    if (rank == 0) std::fprintf(stderr, "vl3_bench_shared_window: every rank must share one node\n");
    MPI_Finalize();
    return 2;
  }
  const int reps = argc > 1 ? std::max(1, std::atoi(argv[1])) : 9;
  const int side = argc > 2 ? std::max(size, std::atoi(argv[2])) : 1024;
  // "copied": the renderer's buffer is its own, so the rows other ranks read are first copied
  // into the window (timed); else the renderer writes straight into it.
  const bool copied = argc > 3 && std::string(argv[3]) == "copied";
  const std::size_t pixels = std::size_t(side) * std::size_t(side);
  // Each rank's segment: its partial; rank 0's also holds the frame after it.
  const std::size_t mine = (pixels + (rank == 0 ? pixels : 0)) * sizeof(vl3::Rgba);
  vl3::Rgba* base = nullptr;
  MPI_Win window;
  MPI_Win_allocate_shared(static_cast<MPI_Aint>(mine), sizeof(vl3::Rgba), MPI_INFO_NULL, node, &base, &window);
  std::vector<vl3::Rgba*> partials(static_cast<std::size_t>(size));
  for (int r = 0; r < size; ++r) {
    MPI_Aint bytes = 0;
    int unit = 0;
    MPI_Win_shared_query(window, r, &bytes, &unit, &partials[static_cast<std::size_t>(r)]);
  }
  vl3::Rgba* frame = partials[0] + pixels;
  const int first = side * rank / size, last = side * (rank + 1) / size;
  const std::size_t offset = std::size_t(first) * std::size_t(side), count = std::size_t(last - first) * side;
  std::vector<double> composites;
  std::vector<vl3::Rgba> own(copied ? pixels : 0);
  for (int i = 0; i < reps + 1; ++i) {
    render(copied ? own.data() : base, pixels, rank);
    MPI_Barrier(node);
    const double start = MPI_Wtime();
    if (copied) {  // all but this rank's own strip, which it reads where it lies
      std::memcpy(base, own.data(), offset * sizeof(vl3::Rgba));
      std::memcpy(base + offset + count, own.data() + offset + count, (pixels - offset - count) * sizeof(vl3::Rgba));
    }
    MPI_Win_sync(window);
    MPI_Barrier(node);
    const auto layer = [&](int r) { return r == rank && copied ? own.data() : partials[static_cast<std::size_t>(r)]; };
    // Front to back in rank order: the strip of the nearest copied, the others blended under it.
    std::memcpy(frame + offset, layer(0) + offset, count * sizeof(vl3::Rgba));
    for (int r = 1; r < size; ++r) vl3::blendUnder(frame + offset, layer(r) + offset, count);
    MPI_Win_sync(window);
    MPI_Barrier(node);
    if (i > 0) composites.push_back(MPI_Wtime() - start);  // the first touches every page
  }
  if (rank == 0) {
    // The bytes read from other ranks' partials and written into rank 0's frame by the others,
    // copied once in one process, as vl3_bench_composite measures its memcpy column.
    const std::size_t moved = ((size - 1) * pixels + (pixels - pixels / size)) * sizeof(vl3::Rgba);
    std::vector<std::byte> from(moved, std::byte{1}), to(moved);
    std::vector<double> copies;
    for (int i = 0; i < 5; ++i) {
      const double start = MPI_Wtime();
      std::memcpy(to.data(), from.data(), moved);
      copies.push_back(MPI_Wtime() - start);
    }
    std::printf(
        "{\"ranks\": %d, \"image\": [%d, %d], \"partials\": \"%s\", \"median_seconds\": %.6g, "
        "\"bytes_moved_all_ranks\": %zu, \"memcpy_seconds_same_bytes\": %.6g}\n",
        size, side, side, copied ? "copied" : "in place", vl3::medianOf(composites), moved, vl3::medianOf(copies));
  }
  MPI_Win_free(&window);
  MPI_Comm_free(&node);
  MPI_Finalize();
  return 0;
}
