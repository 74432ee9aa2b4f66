// The Compositor interface (docs/architecture.md): blends every rank's partial image in
// visibility order into the final image on rank 0, timing stages network and blend.
#pragma once
#include <string>
#include <vector>

#include "vl3/blend_engine.hpp"
#include "vl3/communicator.hpp"
#include "vl3/image.hpp"
#include "vl3/timing.hpp"

namespace vl3 {

struct CompositeOptions {
  std::vector<int> radixK;             // radix-k factors (empty: the default for the rank count)
  bool compress = false;               // send run-length-encoded transparent spans
  BlendEngine* blendEngine = nullptr;  // where pieces are blended (null: core's over on the CPU)
};

// Radix-k's default factors (the compositor and the model's term): N's prime factors,
// merged while a product stays at most 4 (8 -> 4, 2; 12 -> 4, 3; 7 -> 7).
std::vector<int> defaultRadixFactors(int ranks);

class Compositor {
 public:
  virtual ~Compositor() = default;
  virtual std::string name() const = 0;
  // Rejects options that cannot work for `ranks` ranks (vl3::Error naming the flag);
  // called at setup, where every rank can agree on the failure.
  virtual void check(int ranks, const CompositeOptions& options) const {
    (void)ranks;
    (void)options;
  }
  // `partial`: this rank's full-frame partial image. `order`: ranks front to back
  // (order[0] is nearest the camera), the same on every rank. On rank 0, `result`
  // receives the composited image; other ranks leave it untouched.
  virtual void composite(Communicator& comm, const Image& partial, const std::vector<int>& order,
                         const CompositeOptions& options, Image& result, StageTimer& timer) = 0;
};

}  // namespace vl3
