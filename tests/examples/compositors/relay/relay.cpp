// Relay: the partial images pass along a chain from the farthest rank to the nearest, each
// rank blending its own image over what reaches it, in bands of rows so that ranks overlap.
#include <algorithm>

#include "regions.hpp"
#include "vl3/error.hpp"
#include "vl3/parse.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

constexpr int kTag = 40;

int bandRows(const ComponentSettings& settings) {
  const std::int64_t rows = parseInteger(settings.get("relay_rows", "0"), "--relay-rows");
  if (rows < 0 || rows > (1 << 20)) fail("--relay-rows", "must be from 0 (the whole image) to 1048576");
  return static_cast<int>(rows);
}

class Relay final : public Compositor {
 public:
  explicit Relay(const ComponentSettings& settings) : rows_(bandRows(settings)) {}
  std::string name() const override { return "relay"; }

  void composite(Communicator& comm, const Image& partial, const std::vector<int>& order,
                 const CompositeOptions& options, Image& result, StageTimer& timer) override {
    const int width = partial.width(), height = partial.height();
    const auto here = std::find(order.begin(), order.end(), comm.rank());
    if (here == order.end()) throw Error("relay: rank " + std::to_string(comm.rank()) + " is not in the order");
    const auto position = static_cast<std::size_t>(here - order.begin());
    const int step = rows_ > 0 ? std::min(rows_, height) : height;
    if (comm.rank() == 0) compositing::sizeFrame(result, width, height);
    int bands = 0;
    for (int begin = 0; begin < height; begin += step, ++bands) {
      const compositing::Rows rows{begin, std::min(height, begin + step)};
      passOn(comm, order, position, rows, blendBand(comm, partial, order, position, rows, options, timer), width,
             options, result, timer);
    }
    // Rank 0 not nearest the camera: the finished bands come to it from the nearest rank.
    if (comm.rank() == 0 && order.front() != 0)
      for (int begin = 0; begin < height; begin += step) {
        const compositing::Rows rows{begin, std::min(height, begin + step)};
        place(receiveBand(comm, order.front(), rows, width, timer), rows, result);
      }
    comm.flush();
    timer.count("relay_bands", bands);
  }

 private:
  // This rank's rows of `rows` over what the rank behind it passed on (nothing, for the last).
  static std::vector<Rgba> blendBand(Communicator& comm, const Image& partial, const std::vector<int>& order,
                                     std::size_t position, const compositing::Rows& rows,
                                     const CompositeOptions& options, StageTimer& timer) {
    const int width = partial.width();
    const Rgba* mine = partial.pixels().data() + static_cast<std::size_t>(rows.begin) * width;
    const auto count = static_cast<std::size_t>(rows.count()) * width;
    if (position + 1 == order.size()) return std::vector<Rgba>(mine, mine + count);
    std::vector<Rgba> behind = receiveBand(comm, order[position + 1], rows, width, timer);
    std::vector<Rgba> band(count);
    compositing::blendInOrder({PixelSpan{mine, count}, compositing::spanOf(behind)}, width, band.data(), options,
                              timer);
    return band;
  }

  static std::vector<Rgba> receiveBand(Communicator& comm, int source, const compositing::Rows& rows, int width,
                                       StageTimer& timer) {
    auto network = timer.measure(stage::network);
    compositing::Rows got;
    std::vector<Rgba> pixels = compositing::decodeRows(comm.receive(source, kTag), width, got);
    if (got.begin != rows.begin || got.end != rows.end)
      throw Error("relay: rank " + std::to_string(source) + " passed on rows other than the band expected");
    return pixels;
  }

  // Passes the band on toward the camera; the nearest rank's band goes to rank 0.
  static void passOn(Communicator& comm, const std::vector<int>& order, std::size_t position,
                     const compositing::Rows& rows, const std::vector<Rgba>& band, int width,
                     const CompositeOptions& options, Image& result, StageTimer& timer) {
    if (position == 0 && comm.rank() == 0) return place(band, rows, result);
    auto network = timer.measure(stage::network);
    comm.send(position > 0 ? order[position - 1] : 0, kTag,
              compositing::encodeRows(band.data(), width, rows, options.compress));
  }

  static void place(const std::vector<Rgba>& band, const compositing::Rows& rows, Image& result) {
    std::copy(band.begin(), band.end(),
              result.pixels().begin() + static_cast<std::ptrdiff_t>(rows.begin) * result.width());
  }

  int rows_;
};

}  // namespace

void registerRelay(CompositorRegistry& registry) {
  registry.addType<Relay>("relay", -1, "example: images passed along a chain, farthest first, in bands of rows");
}

}  // namespace vl3
