// Relay: the partial images pass along a chain from the farthest rank to the nearest, each
// rank blending its own image over what reaches it, in bands of rows so that ranks overlap;
// only the active pixels travel, in the wire format asked for.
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
    using namespace compositing;
    const int width = partial.width(), height = partial.height();
    const auto here = std::find(order.begin(), order.end(), comm.rank());
    if (here == order.end()) throw Error("relay: rank " + std::to_string(comm.rank()) + " is not in the order");
    const auto position = static_cast<std::size_t>(here - order.begin());
    std::vector<PixelRect> rects;
    {
      auto network = timer.measure(stage::network);
      rects = activeRects(comm, partial.active());
    }
    // What reaches each position: its rank's active pixels and those of every rank behind it.
    std::vector<PixelRect> reaching(order.size() + 1);
    for (std::size_t p = order.size(); p-- > 0;)
      reaching[p] = unite(rects[static_cast<std::size_t>(order[p])], reaching[p + 1]);
    const Wire wire = wireOf(options, partial.transparentShare());
    const Held own{{0, height}, partial.pixels().data(), partial.active()};
    const int step = rows_ > 0 ? std::min(rows_, height) : height;
    if (comm.rank() == 0) sizeFrame(result, width, height);
    int bands = 0;
    for (int begin = 0; begin < height; begin += step, ++bands) {
      const Rows rows{begin, std::min(height, begin + step)};
      if (bands >= 2) comm.flush();  // the band two back has left: its buffers may be written again
      Piece behind;
      if (position + 1 < order.size()) {
        auto network = timer.measure(stage::network);
        behind = receivePiece(comm, order[position + 1], kTag, rows,
                              intersect(reaching[position + 1], rowsRect(rows, width)), width, incoming_);
      }
      const bool last = position == 0 && comm.rank() == 0;  // nearest and rank 0: straight into the frame
      auto& band = bands_[bands % 2];
      if (!last) band.resize(static_cast<std::size_t>(rows.count()) * static_cast<std::size_t>(width));
      Rgba* out = last ? result.pixels().data() + static_cast<std::ptrdiff_t>(begin) * width : band.data();
      blendPieces({pieceOf(own, rows, width), behind}, rows, rows, width, out, options, timer);
      if (last) continue;
      auto network = timer.measure(stage::network);
      sendPiece(comm, position > 0 ? order[position - 1] : 0, kTag,
                {rows, out, intersect(reaching[position], rowsRect(rows, width))}, rows, width, wire,
                outgoing_[bands % 2], timer);
    }
    // Rank 0 not nearest the camera: the finished bands come to it from the nearest rank.
    if (comm.rank() == 0 && order.front() != 0)
      for (int begin = 0; begin < height; begin += step) {
        const Rows rows{begin, std::min(height, begin + step)};
        Piece band;
        {
          auto network = timer.measure(stage::network);
          band = receivePiece(comm, order.front(), kTag, rows, intersect(reaching[0], rowsRect(rows, width)), width,
                              incoming_);
        }
        blendPieces({band}, {0, height}, rows, width, result.pixels().data(), options, timer);
      }
    comm.flush();
    timer.count("relay_bands", bands);
  }

 private:
  int rows_;
  std::vector<Rgba> bands_[2];  // a band and the one before it, whose send may still be going
  compositing::Outgoing outgoing_[2];
  Message incoming_;
};

}  // namespace

void registerRelay(CompositorRegistry& registry) {
  registry.addType<Relay>("relay", -1, "example: images passed along a chain, farthest first, in bands of rows");
}

}  // namespace vl3
