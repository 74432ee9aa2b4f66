// Radix-k: rounds of k-way exchanges within groups of ranks adjacent in visibility
// order, the k-vector settable (--radix-k 4,2) with a default from N's factors.
#include "radix_exchange.hpp"
#include "vl3/error.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

class RadixK final : public compositing::StripCompositor {
 public:
  std::string name() const override { return "radix-k"; }

  void check(int ranks, const CompositeOptions& options) const override {
    long product = 1;
    for (int k : options.radixK) {
      if (k < 2) fail("--radix-k", "every factor must be at least 2, got " + std::to_string(k));
      product *= k;
    }
    if (!options.radixK.empty() && product != ranks)
      fail("--radix-k",
           "the factors multiply to " + std::to_string(product) + " but there are " + std::to_string(ranks) + " ranks");
  }

 protected:
  std::vector<int> rounds(int ranks, const CompositeOptions& options) const override {
    check(ranks, options);
    return options.radixK.empty() ? defaultRadixFactors(ranks) : options.radixK;
  }
};

}  // namespace

void registerRadixK(CompositorRegistry& registry) {
  registry.addType<RadixK>("radix-k", 8, "k-way exchange rounds (--radix-k 4,2; default from N's factors)");
}

}  // namespace vl3
