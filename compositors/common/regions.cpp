// Wire format: a header (rows, width, compressed flag) then either every pixel, or
// alternating runs: a count of fully transparent pixels, a count of others, their values.
#include "regions.hpp"

#include <algorithm>
#include <cstddef>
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

namespace {

Header readHeader(Reader& reader, int width) {
  const auto header = reader.read<Header>();
  if (header.width != width || header.end < header.begin)
    throw Error("compositing: image message for a different image size");
  return header;
}

// The header's rows into `out`, which holds them all; transparent runs are left as they are.
void decodeBody(Reader& reader, const Header& header, Rgba* out) {
  const auto count = static_cast<std::size_t>(header.end - header.begin) * static_cast<std::size_t>(header.width);
  if (!header.compressed) {
    reader.take(out, count * sizeof(Rgba));
    return;
  }
  std::size_t i = 0;
  while (i < count) {
    const auto clear = reader.read<std::uint32_t>();
    const auto visible = reader.read<std::uint32_t>();
    if (i + clear + visible > count) throw Error("compositing: run lengths overflow the region");
    std::fill(out + i, out + i + clear, Rgba(0.0f));
    i += clear;
    reader.take(out + i, visible * sizeof(Rgba));
    i += visible;
  }
}

}  // namespace

std::vector<Rgba> decodeRows(const Message& message, int width, Rows& rows) {
  Reader reader(message);
  const auto header = readHeader(reader, width);
  rows = {header.begin, header.end};
  std::vector<Rgba> pixels(static_cast<std::size_t>(rows.count()) * static_cast<std::size_t>(width));
  decodeBody(reader, header, pixels.data());
  return pixels;
}

void decodeRowsIntoFrame(const Message& message, int width, int height, Rgba* frame) {
  Reader reader(message);
  const auto header = readHeader(reader, width);
  if (header.begin < 0 || header.end > height) throw Error("compositing: a rank sent rows outside the image");
  decodeBody(reader, header, frame + static_cast<std::size_t>(header.begin) * static_cast<std::size_t>(width));
}

BlendEngine& blendEngineOf(const CompositeOptions& options) {
  static thread_local CpuBlendEngine cpu;
  return options.blendEngine ? *options.blendEngine : cpu;
}

void blendInOrder(const std::vector<PixelSpan>& pieces, int width, Rgba* out, const CompositeOptions& options,
                  StageTimer& timer) {
  blendEngineOf(options).blendInOrder(pieces, width, out, timer);
}

PixelSpan spanOf(const std::vector<Rgba>& pixels) { return {pixels.data(), pixels.size()}; }

void sizeFrame(Image& result, int width, int height) {
  if (result.width() != width || result.height() != height) result = Image(width, height);
}

void gatherToRoot(Communicator& comm, const std::vector<Rgba>& mine, const Rows& rows, int width, int height,
                  bool holdsRegion, bool compress, Image& result, StageTimer& timer) {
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
  sizeFrame(result, width, height);
  if (holdsRegion)
    std::copy(mine.begin(), mine.end(), result.pixels().begin() + static_cast<std::ptrdiff_t>(rows.begin) * width);
  for (int r = 1; r < comm.size(); ++r) {
    if (holders[static_cast<std::size_t>(r)].front() == std::byte{0}) continue;
    decodeRowsIntoFrame(comm.receive(r, kGatherTag), width, height, result.pixels().data());
  }
}

}  // namespace vl3::compositing
