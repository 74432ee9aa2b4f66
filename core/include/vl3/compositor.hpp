// The Compositor interface (docs/architecture.md): blends every rank's partial image in
// visibility order into the final image on rank 0, timing stages network and blend.
#pragma once
#include <functional>
#include <memory>
#include <memory_resource>
#include <string>
#include <vector>

#include "vl3/blend_engine.hpp"
#include "vl3/communicator.hpp"
#include "vl3/image.hpp"
#include "vl3/timing.hpp"
#include "vl3/wire.hpp"

namespace vl3 {

// Where every rank's partial image lies in memory that all ranks share, and a frame-sized area
// of each where it may leave its final rows (Communicator::shareMemory; docs/distributed.md,
// "In place on one node"): a compositor may read the others' pixels there instead of sending them.
// Each rank then waits at a barrier before it returns, since others may still read its partial;
// rank 0 reads the others' final rows after it.
struct InPlace {
  std::vector<const Rgba*> partials;  // by rank, each a full frame (empty: nothing shared)
  std::vector<Rgba*> strips;          // by rank, each a full frame's room; rows at their frame offsets
  bool on() const { return !partials.empty(); }
};

// A rank's partial image in memory the ranks share, with room for its final rows after it, and
// where every rank's lie (InPlace). Made and released by every rank together.
class SharedPartials {
 public:
  // Collective: null on every rank where the ranks share no memory (`whyNot` says why).
  static std::unique_ptr<SharedPartials> make(Communicator& comm, int width, int height, std::string& whyNot);
  Image& partial() { return *partial_; }
  const InPlace& inPlace() const { return inPlace_; }
  // Collective: gives the memory back (SharedSegments::release); dropped without it, the memory
  // stays until the process ends.
  void release();

 private:
  SharedPartials() = default;
  // Destroyed in this order's reverse: the image, its memory resource, the memory.
  std::unique_ptr<SharedSegments> segments_;
  std::unique_ptr<std::pmr::monotonic_buffer_resource> memory_;
  std::unique_ptr<Image> partial_;
  InPlace inPlace_;
};

struct CompositeOptions {
  std::vector<int> radixK;                // radix-k factors (empty: the default for the rank count)
  bool compress = false;                  // send run-length-encoded transparent spans
  BlendEngine* blendEngine = nullptr;     // where pieces are blended (null: core's over on the CPU)
  WireFormat wire = WireFormat::Float32;  // how partial images travel between ranks
  // --compress unset: run-length encode where it pays, by the model's terms: the bytes the
  // transparent share of a partial's active pixels saves at linkBytesPerSecond, against
  // runsSecondsPerPixel more to encode each active pixel (docs/distributed.md).
  bool compressAuto = false;
  double linkBytesPerSecond = 0;
  double runsSecondsPerPixel = 0;
  InPlace inPlace;
};

// Whether a partial `transparentShare` transparent in its active rectangle travels as runs:
// --compress on, or left to the model and the bytes saved take longer than the encoding.
bool sendsRuns(const CompositeOptions& options, double transparentShare);
// What --compress auto weighs where no calibration gives this machine's link: this project's
// machine measured (bench/bench_composite.cpp, docs/distributed.md) MPI's shared memory
// moving 14 GB/s, and the run encoder taking 1 ns more per active pixel than raw rows.
inline constexpr double kDefaultLinkBytesPerSecond = 14e9;
inline constexpr double kRunsSecondsPerPixel = 1e-9;

// How a compositor's exchange runs, as the performance model costs it (docs/model.md). Each
// compositor folder declares its own (exchange.cpp), compiled in or not, so the model names no
// compositor and a build predicts one it does not run.
struct ExchangeShape {
  enum class Kind {
    Gather,      // every partial image to one rank, blended there (the paper's serial direct-send)
    DirectSend,  // every rank receives its strip of every image (the paper's parallel direct-send)
    SwapRounds,  // rounds of k-way exchanges within groups, then the strips gathered
  };
  std::string compositor;
  Kind kind = Kind::SwapRounds;
  bool foldsToPowerOfTwo = false;  // ranks past the largest power of two first fold into it
  // SwapRounds: each round's k for this many ranks (the exchanging ones, after any fold); for
  // one that does not fold, --radix-k's factors take their place when given.
  std::function<std::vector<int>(int ranks)> rounds;
};
using ExchangeShapes = std::vector<ExchangeShape>;

// The largest power of two at most `ranks`: the ranks a folding exchange keeps.
int largestPowerOfTwo(int ranks);
// The exchange `compositor` declares among `shapes`, or null when it declares none.
const ExchangeShape* findExchange(const ExchangeShapes& shapes, const std::string& compositor);

// How often one pixel's layers are encoded on their way to the final image through `shape`'s
// exchange of `ranks` ranks (with the gather to rank 0 when `gathered`): `stages` encodings
// deep (the fold, each round, the gather), `edges` encoded values in all (docs/distributed.md).
WireEncodings wireEncodings(const ExchangeShape& shape, int ranks, bool gathered);
// --wire auto for `ranks` ranks of an exchange shaped so (null: float32, nothing to bound it):
// the smallest format within kWireErrorBudget for its encodings, the frame gathered to rank 0.
WireFormat autoWire(const ExchangeShape* shape, int ranks);

// Radix-k's default factors (the compositor and the model's term): N's prime factors,
// merged while a product stays at most 4 (8 -> 4, 2; 12 -> 4, 3; 7 -> 7).
std::vector<int> defaultRadixFactors(int ranks);

// The rows of the final image one rank holds once compositing is done, before anything is
// gathered: where per-rank encoding starts (docs/streaming.md).
struct ImageShare {
  int width = 0, height = 0;  // the whole frame's
  int firstRow = 0;
  int rowCount = 0;  // 0: this rank holds none
  Pixels pixels;     // rowCount rows of `width`, from firstRow
};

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
  // As composite, but each rank keeps the rows it holds at the end in `share` and nothing is
  // gathered. This default composites to rank 0, which then holds every row (serial
  // direct-send's shape); compositors that leave each rank a strip override it.
  virtual void compositeShare(Communicator& comm, const Image& partial, const std::vector<int>& order,
                              const CompositeOptions& options, ImageShare& share, StageTimer& timer);
};

}  // namespace vl3
