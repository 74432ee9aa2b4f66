// Parallel direct-send (paper section 4.2.2): the image is split into N strips; rank i
// blends strip i from every partial image, then rank 0 gathers the strips.
#include "radix_exchange.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

class ParallelDirectSend final : public compositing::StripCompositor {
 public:
  std::string name() const override { return "parallel-direct-send"; }

 protected:
  // One radix-k round with k = N is exactly direct-send.
  std::vector<int> rounds(int ranks, const CompositeOptions&) const override { return {ranks}; }
};

}  // namespace

void registerParallelDirectSend(CompositorRegistry& registry) {
  registry.addType<ParallelDirectSend>("parallel-direct-send", 10,
                                       "N strips, each blended by one rank, gathered on rank 0 (paper 4.2.2)");
}

}  // namespace vl3
