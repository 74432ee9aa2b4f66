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
  bool foldsToPowerOfTwo() const override { return true; }
  std::vector<int> rounds(int ranks, const CompositeOptions&) const override {
    return std::vector<int>(static_cast<std::size_t>(std::countr_zero(static_cast<unsigned>(ranks))), 2);
  }
};

}  // namespace

void registerBinarySwap(CompositorRegistry& registry) {
  registry.addType<BinarySwap>("binary-swap", 5, "pairwise half-image swaps, with a fold for non-power-of-two N");
}

}  // namespace vl3
