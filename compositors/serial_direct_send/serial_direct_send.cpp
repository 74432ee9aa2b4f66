// Serial direct-send (paper section 4.2.1): every rank sends its partial image (its active
// rectangle) to rank 0, which blends them front to back.
#include "regions.hpp"
#include "vl3/error.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

constexpr int kTag = 10;

class SerialDirectSend final : public Compositor {
 public:
  std::string name() const override { return "serial-direct-send"; }

  void composite(Communicator& comm, const Image& partial, const std::vector<int>& order,
                 const CompositeOptions& options, Image& result, StageTimer& timer) override {
    using namespace compositing;
    const int width = partial.width();
    const Rows all{0, partial.height()};
    const Held own{all, partial.pixels().data(), partial.active()};
    const bool inPlace = options.inPlace.on();  // rank 0 reads every partial where it lies
    std::vector<PixelRect> rects;
    {
      auto network = timer.measure(stage::network);
      rects = activeRects(comm, partial.active());  // rank 0 waits only for ranks with pixels
      if (comm.rank() != 0 && !inPlace) {
        sendPiece(comm, 0, kTag, own, all, width, wireOf(options, partial.transparentShare()), outgoing_, timer);
        comm.flush();
        return;
      }
    }
    if (comm.rank() == 0) {
      std::vector<Piece> layers(order.size());
      incoming_.resize(order.size());
      {
        auto network = timer.measure(stage::network);
        for (std::size_t i = 0; i < order.size(); ++i) {
          const int rank = order[i];
          const PixelRect& rect = rects[static_cast<std::size_t>(rank)];
          layers[i] = rank == 0 ? pieceOf(own, all, width)
                      : inPlace ? inPlacePiece(options.inPlace.partials.at(static_cast<std::size_t>(rank)), rect, all,
                                               width, timer)
                                : receivePiece(comm, rank, kTag, all, rect, width, incoming_[i]);
        }
      }
      sizeFrame(result, width, partial.height());
      blendPieces(layers, all, all, width, result.pixels().data(), options, timer);
    }
    if (inPlace) waitForEveryRank(comm, timer);
  }

 private:
  compositing::Outgoing outgoing_;  // kept across frames, as the messages are
  std::vector<Message> incoming_;
};

}  // namespace

void registerSerialDirectSend(CompositorRegistry& registry) {
  registry.addType<SerialDirectSend>("serial-direct-send", 0,
                                     "all partial images to rank 0, blended there (paper 4.2.1)");
}

}  // namespace vl3
