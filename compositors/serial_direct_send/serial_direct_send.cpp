// Serial direct-send (paper section 4.2.1): every rank sends its whole partial image
// to rank 0, which blends them front to back.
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
    const int width = partial.width();
    const compositing::Rows all{0, partial.height()};
    if (comm.rank() != 0) {
      auto network = timer.measure(stage::network);
      comm.send(0, kTag, compositing::encodeRows(partial.pixels().data(), width, all, options.compress));
      comm.flush();
      return;
    }
    std::vector<std::vector<Rgba>> received(order.size());
    std::vector<PixelSpan> layers(order.size());
    {
      auto network = timer.measure(stage::network);
      for (std::size_t i = 0; i < order.size(); ++i) {
        if (order[i] == 0) {
          layers[i] = compositing::spanOf(partial.pixels());
          continue;
        }
        compositing::Rows rows;
        received[i] = compositing::decodeRows(comm.receive(order[i], kTag), width, rows);
        if (rows.begin != all.begin || rows.end != all.end)
          throw Error("compositing: rank " + std::to_string(order[i]) + " sent a partial image of the wrong size");
        layers[i] = compositing::spanOf(received[i]);
      }
    }
    compositing::sizeFrame(result, width, partial.height());
    compositing::blendInOrder(layers, width, result.pixels().data(), options, timer);
  }
};

}  // namespace

void registerSerialDirectSend(CompositorRegistry& registry) {
  registry.addType<SerialDirectSend>("serial-direct-send", 0,
                                     "all partial images to rank 0, blended there (paper 4.2.1)");
}

}  // namespace vl3
