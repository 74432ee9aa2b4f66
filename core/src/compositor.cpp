// What core holds for every compositor: radix-k's default factors, shared by the radix-k
// compositor and the model's radix-k term, the default share (all rows on rank 0), and the
// communicator's copying sendParts.
#include "vl3/compositor.hpp"

#include <algorithm>
#include <cstring>

#include "vl3/communicator.hpp"

namespace vl3 {

std::vector<int> defaultRadixFactors(int ranks) {
  std::vector<int> primes;
  for (int n = ranks, p = 2; n > 1; ++p)
    while (n % p == 0) {
      primes.push_back(p);
      n /= p;
    }
  std::vector<int> factors;
  for (int p : primes) {
    if (!factors.empty() && factors.back() * p <= 4)
      factors.back() *= p;
    else
      factors.push_back(p);
  }
  std::sort(factors.rbegin(), factors.rend());
  return factors;
}

bool sendsRuns(const CompositeOptions& options, double transparentShare) {
  if (options.compress) return true;
  if (!options.compressAuto || options.linkBytesPerSecond <= 0) return false;
  const double saved = transparentShare * static_cast<double>(wireBytesPerPixel(options.wire));
  return saved / options.linkBytesPerSecond > options.runsSecondsPerPixel;
}

int largestPowerOfTwo(int ranks) {
  int power = 1;
  while (power * 2 <= ranks) power *= 2;
  return power;
}

const ExchangeShape* findExchange(const ExchangeShapes& shapes, const std::string& compositor) {
  for (const ExchangeShape& shape : shapes)
    if (shape.compositor == compositor) return &shape;
  return nullptr;
}

WireEncodings wireEncodings(const ExchangeShape& shape, int ranks, bool gathered) {
  if (ranks <= 1) return {};
  const int back = gathered ? 1 : 0;
  if (shape.kind == ExchangeShape::Kind::Gather) return {1, ranks - 1};
  if (shape.kind == ExchangeShape::Kind::DirectSend) return {1 + back, ranks - 1 + back};
  const int power = largestPowerOfTwo(ranks);
  const int fold = shape.foldsToPowerOfTwo && power != ranks ? 1 : 0;
  WireEncodings encodings{fold + back, fold + back};
  for (int k : shape.rounds(shape.foldsToPowerOfTwo ? power : ranks)) {
    encodings.stages += 1;
    encodings.edges += k - 1;
  }
  return encodings;
}

WireFormat autoWire(const ExchangeShape* shape, int ranks) {
  return shape ? smallestWireWithin(wireEncodings(*shape, ranks, true)) : WireFormat::Float32;
}

std::unique_ptr<SharedSegments> Communicator::shareMemory(std::size_t bytes, std::string& why) {
  (void)bytes;
  why = "this communicator shares no memory between ranks";
  return nullptr;
}

std::unique_ptr<SharedPartials> SharedPartials::make(Communicator& comm, int width, int height, std::string& whyNot) {
  checkImageSize(width, height, "shared partial image");
  const std::size_t frameBytes = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * sizeof(Rgba);
  // The final rows' room is a whole frame at their offsets: only the pages a rank writes are used.
  auto segments = comm.shareMemory(2 * frameBytes, whyNot);
  if (!segments) return nullptr;
  std::unique_ptr<SharedPartials> shared(new SharedPartials);
  shared->segments_ = std::move(segments);
  shared->memory_ = std::make_unique<std::pmr::monotonic_buffer_resource>(shared->segments_->segment(comm.rank()),
                                                                          frameBytes, std::pmr::null_memory_resource());
  shared->partial_ = std::make_unique<Image>(width, height, shared->memory_.get());
  for (int r = 0; r < comm.size(); ++r) {
    std::byte* segment = shared->segments_->segment(r);
    shared->inPlace_.partials.push_back(reinterpret_cast<const Rgba*>(segment));
    shared->inPlace_.strips.push_back(reinterpret_cast<Rgba*>(segment + frameBytes));
  }
  return shared;
}

void SharedPartials::release() {
  partial_.reset();
  memory_.reset();
  inPlace_ = {};
  segments_->release();
}

void Communicator::sendParts(int destination, int tag, const std::vector<Bytes>& parts) {
  std::size_t total = 0;
  for (const Bytes& part : parts) total += part.size;
  Message message(total);
  std::size_t offset = 0;
  for (const Bytes& part : parts) {
    if (part.size) std::memcpy(message.data() + offset, part.data, part.size);
    offset += part.size;
  }
  send(destination, tag, std::move(message));
}

void Compositor::compositeShare(Communicator& comm, const Image& partial, const std::vector<int>& order,
                                const CompositeOptions& options, ImageShare& share, StageTimer& timer) {
  Image result;
  composite(comm, partial, order, options, result, timer);
  share = ImageShare{partial.width(), partial.height(), 0, 0, {}};
  if (comm.rank() != 0) return;
  share.rowCount = partial.height();
  share.pixels = std::move(result.pixels());
}

}  // namespace vl3
