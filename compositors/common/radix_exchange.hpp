// Radix-k rounds (Peterka et al.): in round i, groups of k_i ranks adjacent in visibility
// order split their common region k_i ways and exchange the pieces. Parallel direct-send is
// the single round k = N; binary swap is all k = 2 after a fold to a power of two.
#pragma once
#include <vector>

#include "regions.hpp"

namespace vl3::compositing {

// Buffers a compositor keeps across frames: a frame's messages and blends land in pages the
// previous frame already touched (a fresh page costs ~0.3 GB/s on first touch).
struct Workspace {
  Pixels blended[2];                  // round r blends into blended[r % 2]
  Pixels folded;                      // a fold's front rank's blend
  std::vector<Message> incoming;      // one per member of a round
  std::vector<Outgoing> outgoing[2];  // round r's sends, kept until the next round's flush
  Outgoing single;                    // a fold's one send
  std::vector<Outgoing> gathering;    // the gather's pieces, sent as the last round blends them
  Message received;                   // a fold's or the gather's one receive
};

// The rows and active rectangle one rank holds when the exchange is done; every rank knows
// every holder's, so nothing transparent is sent or waited for.
struct Holding {
  int rank = 0;
  Rows rows;
  PixelRect active;
};

struct RegionResult {
  Held held;                      // this rank's, when `holds`
  bool holds = false;             // false for ranks folded away before the rounds
  int buffer = -1;                // which workspace.blended holds held's pixels (-1: another)
  bool inFrame = false;           // held's pixels are already the frame's rows
  std::vector<Holding> holdings;  // every holder's, on every rank
};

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
  // Each round's k for `ranks` exchanging ranks (their product must be `ranks`).
  virtual std::vector<int> rounds(int ranks, const CompositeOptions& options) const = 0;
  // Whether N ranks first fold to the largest power of two P <= N: the first N - P pairs of
  // neighbours in visibility order send back to front.
  virtual bool foldsToPowerOfTwo() const { return false; }

 private:
  // `gathered`: the frame is gathered to rank 0, whose last round blends into `frame`, while
  // every other holder sends its strip piece by piece as its last round blends it.
  RegionResult exchange(Communicator& comm, const Image& partial, const std::vector<int>& order,
                        const CompositeOptions& options, StageTimer& timer, bool gathered, Rgba* frame);
  void fold(Communicator& comm, const Fold& plan, std::vector<PixelRect>& rects, Held& held, int width,
            const Wire& wire, const CompositeOptions& options, StageTimer& timer);
  Workspace workspace_;
};

}  // namespace vl3::compositing
