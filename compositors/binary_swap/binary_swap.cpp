// Binary swap: log2(N) rounds of pairwise half-image exchanges; for N not a power of
// two, neighbouring ranks in visibility order first fold into the largest power of two.
#include <bit>

#include "radix_exchange.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

class BinarySwap final : public compositing::StripCompositor {
 public:
  std::string name() const override { return "binary-swap"; }

 protected:
  compositing::RegionResult exchange(Communicator& comm, const Image& partial, const std::vector<int>& order,
                                     const CompositeOptions& options, StageTimer& timer) override {
    Image folded;
    const auto active = compositing::foldToPowerOfTwo(comm, partial, folded, order, options, timer);
    const std::vector<int> halves(static_cast<std::size_t>(std::countr_zero(active.size())), 2);
    return compositing::radixExchange(comm, folded.pixelCount() ? folded : partial, active, halves, options, timer);
  }
};

}  // namespace

void registerBinarySwap(CompositorRegistry& registry) {
  registry.addType<BinarySwap>("binary-swap", 5, "pairwise half-image swaps, with a fold for non-power-of-two N");
}

}  // namespace vl3
