// Compositing benchmark, run under mpiexec: each compositor's time for one full-frame
// composite at several image sizes, next to a plain memory copy of the bytes it moved.
// Prints one JSON object per (compositor, size) on rank 0.
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>

#include "vl3/comm/mpi_communicator.hpp"
#include "vl3/registry.hpp"
#include "vl3/timing.hpp"

namespace {

using namespace vl3;
using Clock = std::chrono::steady_clock;

// A partial image as a block would leave it: a band of semi-transparent colour.
Image partialFor(int rank, int ranks, int side) {
  Image image(side, side);
  const int begin = side * rank / ranks / 2, end = side - begin;
  for (int y = 0; y < side; ++y)
    for (int x = begin; x < end; ++x) {
      const float a = 0.05f + 0.5f * static_cast<float>((x + y + rank) % 17) / 17.0f;
      image.at(x, y) = Rgba(0.8f * a, 0.5f * a, 0.2f * a, a);
    }
  return image;
}

double memcpySeconds(std::size_t bytes) {
  std::vector<std::byte> from(bytes, std::byte{1}), to(bytes);
  std::vector<double> times;
  for (int i = 0; i < 5; ++i) {
    const auto start = Clock::now();
    std::memcpy(to.data(), from.data(), bytes);
    times.push_back(std::chrono::duration<double>(Clock::now() - start).count());
  }
  return medianOf(times);
}

}  // namespace

int main(int argc, char** argv) {
  MpiSession session(argc, argv);
  MpiCommunicator comm;
  const int repetitions = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  std::vector<int> order(static_cast<std::size_t>(comm.size()));
  for (int r = 0; r < comm.size(); ++r) order[static_cast<std::size_t>(r)] = r;
  for (int side : {1024, 2048}) {
    const Image partial = partialFor(comm.rank(), comm.size(), side);
    for (const auto* entry : builtinRegistries().compositors.entries()) {
      auto compositor = entry->factory({});
      std::vector<double> totals, networks, blends;
      double bytes = 0;
      for (int i = 0; i < repetitions; ++i) {
        Image result(side, side);
        StageTimer timer;
        const double before = comm.bytesSent();
        comm.barrier();
        const auto start = Clock::now();
        compositor->composite(comm, partial, order, {}, result, timer);
        double mine[3] = {std::chrono::duration<double>(Clock::now() - start).count(), timer.seconds(stage::network),
                          timer.seconds(stage::blend)};
        double slowest[3];
        MPI_Allreduce(mine, slowest, 3, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
        double sent = comm.bytesSent() - before, allSent = 0;
        MPI_Allreduce(&sent, &allSent, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
        totals.push_back(slowest[0]);
        networks.push_back(slowest[1]);
        blends.push_back(slowest[2]);
        bytes = allSent;
      }
      if (comm.rank() == 0) {
        nlohmann::json row = {{"compositor", entry->name},
                              {"ranks", comm.size()},
                              {"image", {side, side}},
                              {"median_seconds", medianOf(totals)},
                              {"median_network_seconds", medianOf(networks)},
                              {"median_blend_seconds", medianOf(blends)},
                              {"bytes_sent_all_ranks", bytes},
                              {"memcpy_seconds_same_bytes", memcpySeconds(static_cast<std::size_t>(bytes))}};
        std::cout << row.dump() << std::endl;
      }
    }
  }
  return 0;
}
