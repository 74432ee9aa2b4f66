// Wire format: a header (rows, width, compressed flag) then either every pixel, or
// alternating runs: a count of fully transparent pixels, a count of others, their values.
#include "regions.hpp"

#include <cstdint>
#include <cstring>

#include "vl3/error.hpp"

namespace vl3::compositing {
namespace {

struct Header {
  std::int32_t begin, end, width, compressed;
};

void appendBytes(Message& message, const void* data, std::size_t bytes) {
  const std::size_t old = message.size();
  message.resize(old + bytes);
  if (bytes) std::memcpy(message.data() + old, data, bytes);
}

template <class T>
void append(Message& message, const T& value) {
  appendBytes(message, &value, sizeof(T));
}

void appendPixels(Message& message, const Rgba* pixels, std::size_t count) {
  appendBytes(message, pixels, count * sizeof(Rgba));
}

bool transparent(const Rgba& p) { return p.r == 0.0f && p.g == 0.0f && p.b == 0.0f && p.a == 0.0f; }

class Reader {
 public:
  explicit Reader(const Message& message) : message_(message) {}
  template <class T>
  T read() {
    T value;
    take(&value, sizeof(T));
    return value;
  }
  void take(void* out, std::size_t bytes) {
    if (offset_ + bytes > message_.size()) throw Error("compositing: truncated image message");
    if (bytes == 0) return;  // an empty region: `out` may be null
    std::memcpy(out, message_.data() + offset_, bytes);
    offset_ += bytes;
  }

 private:
  const Message& message_;
  std::size_t offset_ = 0;
};

}  // namespace

Rows splitRows(const Rows& rows, int pieces, int index) {
  const long total = rows.count();
  return {rows.begin + static_cast<int>(total * index / pieces),
          rows.begin + static_cast<int>(total * (index + 1) / pieces)};
}

Message encodeRows(const Rgba* pixels, int width, const Rows& rows, bool compress) {
  Message message;
  const auto count = static_cast<std::size_t>(rows.count()) * static_cast<std::size_t>(width);
  append(message, Header{rows.begin, rows.end, width, compress ? 1 : 0});
  if (!compress) {
    appendPixels(message, pixels, count);
    return message;
  }
  std::size_t i = 0;
  while (i < count) {
    std::size_t clear = 0, visible = 0;
    while (i + clear < count && transparent(pixels[i + clear])) ++clear;
    while (i + clear + visible < count && !transparent(pixels[i + clear + visible])) ++visible;
    append(message, static_cast<std::uint32_t>(clear));
    append(message, static_cast<std::uint32_t>(visible));
    appendPixels(message, pixels + i + clear, visible);
    i += clear + visible;
  }
  return message;
}

std::vector<Rgba> decodeRows(const Message& message, int width, Rows& rows) {
  Reader reader(message);
  const auto header = reader.read<Header>();
  if (header.width != width || header.end < header.begin)
    throw Error("compositing: image message for a different image size");
  rows = {header.begin, header.end};
  const auto count = static_cast<std::size_t>(rows.count()) * static_cast<std::size_t>(width);
  std::vector<Rgba> pixels(count, Rgba(0.0f));
  if (!header.compressed) {
    reader.take(pixels.data(), count * sizeof(Rgba));
    return pixels;
  }
  std::size_t i = 0;
  while (i < count) {
    const auto clear = reader.read<std::uint32_t>();
    const auto visible = reader.read<std::uint32_t>();
    if (i + clear + visible > count) throw Error("compositing: run lengths overflow the region");
    i += clear;
    reader.take(pixels.data() + i, visible * sizeof(Rgba));
    i += visible;
  }
  return pixels;
}

BlendEngine& blendEngineOf(const CompositeOptions& options) {
  static thread_local CpuBlendEngine cpu;
  return options.blendEngine ? *options.blendEngine : cpu;
}

std::vector<Rgba> blendInOrder(const std::vector<std::vector<Rgba>>& pieces, int width, const CompositeOptions& options,
                               StageTimer& timer) {
  return blendEngineOf(options).blendInOrder(pieces, width, timer);
}

void gatherToRoot(Communicator& comm, const std::vector<Rgba>& mine, const Rows& rows, int width, bool holdsRegion,
                  bool compress, Image& result, StageTimer& timer) {
  auto network = timer.measure(stage::network);
  // Every rank tells rank 0 whether it holds a region, so rank 0 knows whom to wait for.
  const Message flag{holdsRegion ? std::byte{1} : std::byte{0}};
  const auto holders = comm.allGather(flag);
  if (comm.rank() != 0) {
    if (holdsRegion) {
      comm.send(0, kGatherTag, encodeRows(mine.data(), width, rows, compress));
      comm.flush();
    }
    return;
  }
  if (holdsRegion) std::copy(mine.begin(), mine.end(), result.pixels().begin() + static_cast<long>(rows.begin) * width);
  for (int r = 1; r < comm.size(); ++r) {
    if (holders[static_cast<std::size_t>(r)].front() == std::byte{0}) continue;
    Rows theirs;
    const auto pixels = decodeRows(comm.receive(r, kGatherTag), width, theirs);
    std::copy(pixels.begin(), pixels.end(), result.pixels().begin() + static_cast<long>(theirs.begin) * width);
  }
}

}  // namespace vl3::compositing
