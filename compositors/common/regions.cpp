// Pieces on the wire: a header (rows, width, format, runs, active rectangle) then the active
// pixels converted to the wire format, raw or as runs: a count of transparent pixels, a count
// of others, the others' values. Blends read pieces where they lie: in a message or a buffer.
#include "regions.hpp"

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "vl3/error.hpp"

namespace vl3::compositing {
namespace {

enum HeaderField { kBegin, kEnd, kWidth, kFormat, kRuns, kX0, kY0, kX1, kY1, kFields };

bool transparent(const Rgba& p) { return p.r == 0.0f && p.g == 0.0f && p.b == 0.0f && p.a == 0.0f; }

void appendBytes(Message& message, const void* data, std::size_t bytes) {
  const std::size_t old = message.size();
  message.resize(old + bytes);
  if (bytes) std::memcpy(message.data() + old, data, bytes);
}

std::uint32_t readCount(const std::byte* at) {
  std::uint32_t value;
  std::memcpy(&value, at, sizeof value);
  return value;
}

// Appends the active pixels of rows [y0, y1) as runs (see the file's header).
void encodeRuns(const Rgba* firstRow, std::size_t stride, const PixelRect& r, WireFormat format, Message& body) {
  const std::size_t bpp = wireBytesPerPixel(format);
  constexpr std::size_t kNoRun = ~std::size_t{0};
  std::size_t header = kNoRun;
  std::uint32_t clear = 0, visible = 0;
  const std::uint32_t zero = 0;
  auto closeRun = [&] {
    if (header == kNoRun) return;
    std::memcpy(body.data() + header + 4, &visible, 4);
    header = kNoRun;
    visible = clear = 0;
  };
  for (int y = 0; y < r.height(); ++y) {
    const Rgba* row = firstRow + static_cast<std::size_t>(y) * stride;
    for (int x = 0; x < r.width();) {
      int a = x;
      while (a < r.width() && transparent(row[a])) ++a;
      if (a > x) {
        closeRun();
        clear += static_cast<std::uint32_t>(a - x);
      }
      int b = a;
      while (b < r.width() && !transparent(row[b])) ++b;
      if (b > a) {
        if (header == kNoRun) {
          header = body.size();
          appendBytes(body, &clear, 4);
          appendBytes(body, &zero, 4);
        }
        const std::size_t at = body.size(), n = static_cast<std::size_t>(b - a);
        body.resize(at + n * bpp);
        encodeWire(row + a, n, format, body.data() + at);
        visible += static_cast<std::uint32_t>(n);
      }
      x = b;
    }
  }
  closeRun();
  if (clear > 0) {
    appendBytes(body, &clear, 4);
    appendBytes(body, &zero, 4);
  }
}

// Where a walk through a runs piece has got to: blends visit a piece a band of rows at a time,
// so each band resumes the walk instead of starting it again.
struct RunsCursor {
  std::size_t at = 0;       // bytes of the body read
  std::size_t index = 0;    // pixels of the rectangle passed
  std::size_t visible = 0;  // pixels of the current run of others not yet visited
};

// Calls visit(y, x, count, values) for each stretch of other-than-transparent pixels of a
// runs piece, split at row ends, rows in [part.begin, part.end) only, from where `cursor`
// stopped; it stops at the first row past `part`.
template <class Visit>
void forEachVisible(const Piece& piece, const Rows& part, RunsCursor& cursor, Visit visit) {
  const auto w = static_cast<std::size_t>(piece.active.width());
  const std::size_t bpp = wireBytesPerPixel(piece.format);
  for (;;) {
    if (cursor.visible == 0) {
      if (cursor.at >= piece.bytes) return;
      cursor.index += readCount(piece.data + cursor.at);
      cursor.visible = readCount(piece.data + cursor.at + 4);
      cursor.at += 8;
      continue;
    }
    const int y = piece.active.y0 + static_cast<int>(cursor.index / w);
    const std::size_t x = cursor.index % w, n = std::min(cursor.visible, w - x);
    if (y >= part.end) return;
    if (y >= part.begin) visit(y, piece.active.x0 + static_cast<int>(x), n, piece.data + cursor.at);
    cursor.at += n * bpp;
    cursor.index += n;
    cursor.visible -= n;
  }
}

// A runs body must cover exactly the rectangle and hold every value it announces.
void checkRuns(const Piece& piece) {
  const std::size_t total = pixelsIn(piece.active), bpp = wireBytesPerPixel(piece.format);
  std::size_t at = 0, index = 0;
  while (at < piece.bytes) {
    if (at + 8 > piece.bytes) throw Error("compositing: truncated image message");
    const std::size_t clear = readCount(piece.data + at), visible = readCount(piece.data + at + 4);
    at += 8;
    if (index + clear + visible > total) throw Error("compositing: run lengths overflow the region");
    if (visible * bpp > piece.bytes - at) throw Error("compositing: truncated image message");
    index += clear + visible;
    at += visible * bpp;
  }
  if (index != total)
    throw Error("compositing: runs cover " + std::to_string(index) + " of the region's " + std::to_string(total) +
                " active pixels");
}

Rgba* rowOf(Rgba* out, const Rows& region, int width, int y) {
  return out + static_cast<std::ptrdiff_t>(y - region.begin) * width;
}

const std::byte* pixelAt(const Piece& piece, int x, int y) {
  const std::size_t index =
      static_cast<std::size_t>(y - piece.active.y0) * piece.stride + static_cast<std::size_t>(x - piece.active.x0);
  return piece.data + index * wireBytesPerPixel(piece.format);
}

// accumulated = accumulated over `piece` on rows `part`.
void blendUnderPiece(const Piece& piece, const Rows& region, const Rows& part, int width, Rgba* out,
                     RunsCursor& cursor) {
  if (piece.runs) {
    forEachVisible(piece, part, cursor, [&](int y, int x, std::size_t n, const std::byte* values) {
      blendUnderWire(rowOf(out, region, width, y) + x, values, n, piece.format);
    });
    return;
  }
  const PixelRect r = intersect(piece.active, rowsRect(part, width));
  for (int y = r.y0; y < r.y1; ++y)
    blendUnderWire(rowOf(out, region, width, y) + r.x0, pixelAt(piece, r.x0, y), static_cast<std::size_t>(r.width()),
                   piece.format);
}

void zeroRows(Rgba* out, const Rows& region, int width, const Rows& rows) {
  if (rows.count() > 0)
    std::fill_n(rowOf(out, region, width, rows.begin), static_cast<std::size_t>(rows.count()) * width, Rgba(0.0f));
}

// The first piece's pixels written over `part`, transparent outside its rectangle: the same
// values as blending it over transparent pixels, in one pass.
void placePiece(const Piece& piece, const Rows& region, const Rows& part, int width, Rgba* out, RunsCursor& cursor) {
  const PixelRect r = intersect(piece.active, rowsRect(part, width));
  if (piece.runs || r.empty()) {
    zeroRows(out, region, width, part);
    if (!r.empty()) blendUnderPiece(piece, region, part, width, out, cursor);
    return;
  }
  zeroRows(out, region, width, {part.begin, r.y0});
  zeroRows(out, region, width, {r.y1, part.end});
  for (int y = r.y0; y < r.y1; ++y) {
    Rgba* row = rowOf(out, region, width, y);
    std::fill(row, row + r.x0, Rgba(0.0f));
    std::fill(row + r.x1, row + width, Rgba(0.0f));
    decodeWire(pixelAt(piece, r.x0, y), static_cast<std::size_t>(r.width()), piece.format, row + r.x0);
  }
}

// Rows blended together stay in cache while every piece is blended into them: the output goes
// to memory once and each piece is read once, not once per piece (per-pixel results are the
// same, in the same order).
constexpr std::size_t kBandBytes = 128 * 1024;

void cpuBlendBand(const std::vector<Piece>& pieces, const Rows& region, const Rows& band, int width, Rgba* out,
                  std::vector<RunsCursor>& cursors) {
  const PixelRect bandRect = rowsRect(band, width);
  std::size_t first = 0;
  while (first < pieces.size() && intersect(pieces[first].active, bandRect).empty()) ++first;
  if (first == pieces.size()) return zeroRows(out, region, width, band);
  placePiece(pieces[first], region, band, width, out, cursors[first]);
  for (std::size_t i = first + 1; i < pieces.size(); ++i)
    if (!intersect(pieces[i].active, bandRect).empty())
      blendUnderPiece(pieces[i], region, band, width, out, cursors[i]);
}

void cpuBlend(const std::vector<Piece>& pieces, const Rows& region, const Rows& part, int width, Rgba* out) {
  std::vector<RunsCursor> cursors(pieces.size());
  const int bandRows = std::max(1, static_cast<int>(kBandBytes / (static_cast<std::size_t>(width) * sizeof(Rgba))));
  for (int y = part.begin; y < part.end; y += bandRows)
    cpuBlendBand(pieces, region, {y, std::min(part.end, y + bandRows)}, width, out, cursors);
}

}  // namespace

std::vector<PixelRect> activeRects(Communicator& comm, const PixelRect& mine) {
  const std::int32_t corners[4] = {mine.x0, mine.y0, mine.x1, mine.y1};
  Message message(sizeof corners);
  std::memcpy(message.data(), corners, sizeof corners);
  std::vector<PixelRect> rects;
  for (const Message& theirs : comm.allGather(message)) {
    if (theirs.size() != sizeof corners) throw Error("compositing: a rank sent a malformed active rectangle");
    std::int32_t c[4];
    std::memcpy(c, theirs.data(), sizeof c);
    rects.push_back(PixelRect{c[0], c[1], c[2], c[3]});
  }
  return rects;
}

Wire wireOf(const CompositeOptions& options, double transparentShare) {
  return {options.wire, sendsRuns(options, transparentShare)};
}

Piece pieceOf(const Held& held, const Rows& rows, int width) {
  Piece piece;
  piece.active = intersect(held.active, rowsRect(rows, width));
  piece.stride = static_cast<std::size_t>(width);
  if (piece.active.empty()) return piece;
  const Rgba* first = held.pixels + static_cast<std::size_t>(piece.active.y0 - held.rows.begin) * piece.stride +
                      static_cast<std::size_t>(piece.active.x0);
  piece.data = reinterpret_cast<const std::byte*>(first);
  piece.bytes = ((static_cast<std::size_t>(piece.active.height()) - 1) * piece.stride +
                 static_cast<std::size_t>(piece.active.width())) *
                sizeof(Rgba);
  return piece;
}

void sendPiece(Communicator& comm, int destination, int tag, const Held& held, const Rows& rows, int width,
               const Wire& wire, Outgoing& outgoing, StageTimer& timer) {
  const Piece source = pieceOf(held, rows, width);
  const PixelRect& r = source.active;
  if (r.empty()) return;
  std::int32_t* h = outgoing.header;
  h[kBegin] = rows.begin, h[kEnd] = rows.end, h[kWidth] = width, h[kFormat] = static_cast<std::int32_t>(wire.format);
  h[kRuns] = wire.runs ? 1 : 0, h[kX0] = r.x0, h[kY0] = r.y0, h[kX1] = r.x1, h[kY1] = r.y1;
  std::vector<Communicator::Bytes> parts{{outgoing.header, sizeof outgoing.header}};
  const auto* first = reinterpret_cast<const Rgba*>(source.data);
  const auto rowPixels = static_cast<std::size_t>(r.width());
  if (wire.format == WireFormat::Float32 && !wire.runs && r.width() == width) {
    // Whole rows: one contiguous block, sent from where it lies. (Narrower rectangles are
    // packed: row by row as an MPI derived type, Open MPI's shared memory moved them 2-3x
    // slower than a packed block, bench_composite at 4 ranks.)
    parts.push_back({first, pixelsIn(r) * sizeof(Rgba)});
  } else {
    if (wire.runs) {
      outgoing.body.clear();
      encodeRuns(first, source.stride, r, wire.format, outgoing.body);
      timer.count("runs_bytes", static_cast<double>(outgoing.body.size()));
      timer.count("runs_raw_bytes", static_cast<double>(pixelsIn(r) * wireBytesPerPixel(wire.format)));
    } else {
      const std::size_t bpp = wireBytesPerPixel(wire.format);
      outgoing.body.resize(pixelsIn(r) * bpp);  // a kept buffer of this size already: no pass to clear it
      for (int y = 0; y < r.height(); ++y)
        encodeWire(first + static_cast<std::size_t>(y) * source.stride, rowPixels, wire.format,
                   outgoing.body.data() + static_cast<std::size_t>(y) * rowPixels * bpp);
    }
    parts.push_back({outgoing.body.data(), outgoing.body.size()});
  }
  comm.sendParts(destination, tag, parts);
  timer.count("pixels_sent", static_cast<double>(pixelsIn(r)));
}

Piece inPlacePiece(const Rgba* frame, const PixelRect& active, const Rows& rows, int width, StageTimer& timer) {
  const Piece piece = pieceOf({{0, rows.end}, frame, active}, rows, width);
  timer.count("pixels_in_place", static_cast<double>(pixelsIn(piece.active)));
  return piece;
}

void waitForEveryRank(Communicator& comm, StageTimer& timer) {
  std::atomic_thread_fence(std::memory_order_seq_cst);  // this rank's rows are out before it says so
  if (comm.rank() != 0) return comm.barrier();          // done: no stage of the frame waits for it
  auto network = timer.measure(stage::network);         // rank 0 waits for the others' final rows
  comm.barrier();
}

Piece receivePiece(Communicator& comm, int source, int tag, const Rows& rows, const PixelRect& expected, int width,
                   Message& message) {
  Piece piece;
  piece.active = expected;
  if (expected.empty()) return piece;
  comm.receiveInto(source, tag, message);
  std::int32_t h[kFields];
  if (message.size() < sizeof h) throw Error("compositing: truncated image message");
  std::memcpy(h, message.data(), sizeof h);
  if (h[kWidth] != width) throw Error("compositing: image message for a different image size");
  if (h[kBegin] != rows.begin || h[kEnd] != rows.end) throw Error("compositing: a rank sent rows for the wrong region");
  if (PixelRect{h[kX0], h[kY0], h[kX1], h[kY1]} != expected)
    throw Error("compositing: a rank sent a different active rectangle than it announced");
  if (h[kFormat] < 0 || h[kFormat] > static_cast<int>(WireFormat::Byte) || (h[kRuns] != 0 && h[kRuns] != 1))
    throw Error("compositing: an image message in an unknown wire format");
  piece.format = static_cast<WireFormat>(h[kFormat]);
  piece.runs = h[kRuns] == 1;
  piece.data = message.data() + sizeof h;
  piece.bytes = message.size() - sizeof h;
  piece.stride = static_cast<std::size_t>(expected.width());
  if (piece.runs)
    checkRuns(piece);
  else if (piece.bytes != pixelsIn(expected) * wireBytesPerPixel(piece.format))
    throw Error("compositing: truncated image message");
  return piece;
}

void blendPieces(const std::vector<Piece>& pieces, const Rows& region, const Rows& part, int width, Rgba* out,
                 const CompositeOptions& options, StageTimer& timer) {
  if (!options.blendEngine || dynamic_cast<const CpuBlendEngine*>(options.blendEngine)) {
    auto blend = timer.measure(stage::blend);
    cpuBlend(pieces, region, part, width, out);
    return;
  }
  // Another engine blends float spans of equal length: each piece decoded for it.
  const std::size_t count = static_cast<std::size_t>(part.count()) * static_cast<std::size_t>(width);
  std::vector<std::vector<Rgba>> decoded(pieces.size(), std::vector<Rgba>(count));
  std::vector<PixelSpan> spans;
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    RunsCursor cursor;
    placePiece(pieces[i], part, part, width, decoded[i].data(), cursor);
    spans.push_back({decoded[i].data(), count});
  }
  if (!spans.empty()) options.blendEngine->blendInOrder(spans, width, rowOf(out, region, width, part.begin), timer);
}

void sizeFrame(Image& result, int width, int height) {
  if (result.width() != width || result.height() != height) result = Image(width, height);
}

}  // namespace vl3::compositing
