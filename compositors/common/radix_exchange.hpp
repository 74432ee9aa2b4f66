// Radix-k rounds (Peterka et al.): in round i, groups of k_i ranks adjacent in
// visibility order split their common region k_i ways and exchange the pieces.
// Parallel direct-send is the single round k = N; binary swap is all k = 2.
#pragma once
#include <vector>

#include "regions.hpp"

namespace vl3::compositing {

struct RegionResult {
  Rows rows;                 // the rows this rank holds composited over all ranks
  std::vector<Rgba> pixels;  // those rows' pixels
  bool holds = false;        // false for ranks folded away before the rounds
};

// `own`: this rank's full partial image. `active`: the ranks taking part, front to
// back; the product of `factors` must equal active.size(). Stages network and blend.
RegionResult radixExchange(Communicator& comm, const Image& own, const std::vector<int>& active,
                           const std::vector<int>& factors, const CompositeOptions& options, StageTimer& timer);

// A compositor that leaves each rank a strip of rows (parallel direct-send, binary swap,
// radix-k): it says how the strips come about; composite gathers them to rank 0, and
// compositeShare leaves each rank its own.
class StripCompositor : public Compositor {
 public:
  void composite(Communicator& comm, const Image& partial, const std::vector<int>& order,
                 const CompositeOptions& options, Image& result, StageTimer& timer) final;
  void compositeShare(Communicator& comm, const Image& partial, const std::vector<int>& order,
                      const CompositeOptions& options, ImageShare& share, StageTimer& timer) final;

 protected:
  virtual RegionResult exchange(Communicator& comm, const Image& partial, const std::vector<int>& order,
                                const CompositeOptions& options, StageTimer& timer) = 0;
};

// Folds N ranks to the largest power of two P <= N: the first N - P pairs of
// neighbours in `order` send back to front; returns the remaining ranks, front to
// back. A rank that receives writes `partial` over the received image to `folded`;
// the others leave it empty and go on with `partial`.
std::vector<int> foldToPowerOfTwo(Communicator& comm, const Image& partial, Image& folded,
                                  const std::vector<int>& order, const CompositeOptions& options, StageTimer& timer);

}  // namespace vl3::compositing
