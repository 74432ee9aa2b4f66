// Compositing benchmark, run under mpiexec: each compositor's time for one full-frame composite
// at several image sizes and wire formats (auto as vl3 render picks it, and each one named),
// next to a plain memory copy of the bytes it moved. One JSON object per row on rank 0.
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>

#include "vl3/comm/mpi_communicator.hpp"
#include "vl3/registry.hpp"
#include "vl3/timing.hpp"
#include "vl3/wire.hpp"

namespace {

using namespace vl3;
using Clock = std::chrono::steady_clock;

// A partial image as a block would leave it: a band of semi-transparent colour, of which
// `transparent` is left clear in spans of 32 pixels (what run-length encoding saves).
Image partialFor(int rank, int ranks, int side, double transparent) {
  Image image(side, side);
  const int begin = side * rank / ranks / 2, end = side - begin;
  double covered = 0;
  for (int y = 0; y < side; ++y)
    for (int x = begin; x < end; ++x) {
      if ((x / 32 * 37 + y * 11) % 100 < static_cast<int>(transparent * 100)) continue;
      covered += 1;
      const float a = 0.05f + 0.5f * static_cast<float>((x + y + rank) % 17) / 17.0f;
      image.at(x, y) = Rgba(0.8f * a, 0.5f * a, 0.2f * a, a);
    }
  image.setActive({begin, 0, end, side}, covered);  // as a renderer reports its block's footprint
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
  const std::vector<int> sides = argc > 2 ? std::vector<int>{std::atoi(argv[2])} : std::vector<int>{1024, 2048};
  // With a transparent share: each row again with --compress (runs) on.
  const double transparent = argc > 3 ? std::atof(argv[3]) : 0.0;
  const std::vector<bool> runs = argc > 3 ? std::vector<bool>{false, true} : std::vector<bool>{false};
  for (int side : sides) {
    const Image own = partialFor(comm.rank(), comm.size(), side, transparent);
    // As vl3 render renders on one node: into memory the ranks share, read there in place.
    std::string whyNot;
    const auto shared = SharedPartials::make(comm, side, side, whyNot);
    if (!shared && comm.rank() == 0) std::cerr << "vl3_bench_composite: no rows in place: " << whyNot << "\n";
    if (shared) {
      shared->partial().pixels().assign(own.pixels().begin(), own.pixels().end());
      shared->partial().setActive(own.active(), (1.0 - own.transparentShare()) * double(pixelsIn(own.active())));
    }
    for (const auto* entry : builtinRegistries().compositors.entries()) {
      const WireFormat chosen = autoWire(findExchange(builtinRegistries().exchanges, entry->name), comm.size());
      for (const std::string wire : {"auto, in place", "auto", "float32", "half", "rgba8"})
        for (const bool compress : runs) {
          const bool inPlace = wire == "auto, in place";
          if (inPlace && !shared) continue;
          const Image& partial = inPlace ? shared->partial() : own;
          CompositeOptions options;
          options.compress = compress;
          options.wire = wire.rfind("auto", 0) == 0 ? chosen : *wireFormatNamed(wire);
          if (inPlace) options.inPlace = shared->inPlace();
          auto compositor = entry->factory({});  // kept across repetitions, as a run keeps it
          std::vector<double> totals, networks, blends;
          double bytes = 0, bytesInPlace = 0;
          Image result(side, side);
          for (int i = 0; i < repetitions; ++i) {
            StageTimer timer;
            const double before = comm.bytesSent();
            comm.barrier();
            const auto start = Clock::now();
            compositor->composite(comm, partial, order, options, result, timer);
            double mine[3] = {std::chrono::duration<double>(Clock::now() - start).count(),
                              timer.seconds(stage::network), timer.seconds(stage::blend)};
            double slowest[3];
            MPI_Allreduce(mine, slowest, 3, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
            // What moved between ranks: the messages, and the float32 pixels read in place.
            double moved[2] = {comm.bytesSent() - before, timer.counter("pixels_in_place") * sizeof(Rgba)}, all[2];
            MPI_Allreduce(moved, all, 2, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
            totals.push_back(slowest[0]);
            networks.push_back(slowest[1]);
            blends.push_back(slowest[2]);
            bytes = all[0];
            bytesInPlace = all[1];
          }
          if (comm.rank() == 0) {
            nlohmann::json row = {
                {"compositor", entry->name},
                {"wire", wire.rfind("auto", 0) == 0 ? std::string("auto=") + wireFormatName(chosen) : wire},
                {"in_place", inPlace},
                {"runs", compress},
                {"transparent", transparent},
                {"ranks", comm.size()},
                {"image", {side, side}},
                {"median_seconds", medianOf(totals)},
                {"median_network_seconds", medianOf(networks)},
                {"median_blend_seconds", medianOf(blends)},
                {"bytes_sent_all_ranks", bytes},
                {"bytes_read_in_place_all_ranks", bytesInPlace},
                {"memcpy_seconds_same_bytes", memcpySeconds(static_cast<std::size_t>(bytes + bytesInPlace))}};
            std::cout << row.dump() << std::endl;
          }
        }
    }
  }
  return 0;
}
