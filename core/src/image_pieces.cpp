// PNG writing through libpng, whole or from pieces: a piece's scanlines are deflated apart and
// end on a byte boundary (a sync flush), so rank 0 joins them into one zlib stream (header,
// the pieces in row order, an empty final block, the Adler-32 combined from the pieces').
#include "vl3/image_pieces.hpp"

#include <png.h>
#include <zlib.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>

#include "vl3/error.hpp"

namespace vl3 {
namespace {

constexpr int kBytesPerPixel = 4;

// libpng writing into a vector; `write` runs between the struct's setup and its release.
template <class Body>
std::vector<std::uint8_t> writePngWith(int width, int height, Body&& write) {
  std::vector<std::uint8_t> encoded;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    fail("PNG", "cannot initialise libpng");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    fail("PNG", "libpng failed while encoding");
  }
  png_set_write_fn(
      png, &encoded,
      [](png_structp p, png_bytep data, png_size_t length) {
        auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(p));
        out->insert(out->end(), data, data + length);
      },
      [](png_structp) {});
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, PNG_COLOR_TYPE_RGBA,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  write(png);
  png_destroy_write_struct(&png, &info);
  return encoded;
}

// A filtered row's bytes read as signed, their magnitudes summed: libpng's measure of how well
// the row will compress.
long filteredCost(const std::uint8_t* filtered, std::size_t length) {
  long cost = 0;
  for (std::size_t i = 0; i < length; ++i) {
    const int v = static_cast<std::int8_t>(filtered[i]);
    cost += v < 0 ? -v : v;
  }
  return cost;
}

// One scanline filtered: Up (type 2) or Sub (type 1), whichever measures smaller; Sub alone for
// a piece's first row, whose row above another rank holds. (Paeth and Average compress volume
// renderings no better here and cost more than the deflate.)
void filterRow(const std::uint8_t* row, const std::uint8_t* above, std::size_t length, std::uint8_t* out,
               std::vector<std::uint8_t>& scratch) {
  scratch.resize(length);
  std::uint8_t* sub = scratch.data();
  for (std::size_t i = 0; i < length && i < kBytesPerPixel; ++i) sub[i] = row[i];
  for (std::size_t i = kBytesPerPixel; i < length; ++i) sub[i] = static_cast<std::uint8_t>(row[i] - row[i - kBytesPerPixel]);
  if (above) {
    std::uint8_t* up = out + 1;
    for (std::size_t i = 0; i < length; ++i) up[i] = static_cast<std::uint8_t>(row[i] - above[i]);
    if (filteredCost(up, length) <= filteredCost(sub, length)) {
      out[0] = 2;
      return;
    }
  }
  out[0] = 1;
  std::memcpy(out + 1, sub, length);
}

// Raw deflate (no zlib header of its own) fed a few rows at a time, ended by a sync flush so
// that the next piece starts on a byte. Run-length matching only (Z_RLE): on filtered renderings
// it is five times faster than libpng's default (level 6, Z_FILTERED) for 9% more bytes.
class RowDeflater {
 public:
  explicit RowDeflater(std::size_t expected) {
    if (deflateInit2(&z_, Z_DEFAULT_COMPRESSION, Z_DEFLATED, -15, 8, Z_RLE) != Z_OK)
      fail("PNG", "cannot initialise zlib");
    out_.resize(expected / 16 + 1024);
  }
  ~RowDeflater() { deflateEnd(&z_); }
  RowDeflater(const RowDeflater&) = delete;
  RowDeflater& operator=(const RowDeflater&) = delete;

  void feed(const std::uint8_t* data, std::size_t length, bool last) {
    adler_ = static_cast<std::uint32_t>(adler32_z(adler_, data, length));
    raw_ += length;
    z_.next_in = const_cast<std::uint8_t*>(data);
    z_.avail_in = static_cast<uInt>(length);  // a few rows: far below 4 GiB
    int status = Z_OK;
    do {
      if (produced_ == out_.size()) out_.resize(out_.size() * 2);
      const std::size_t room = std::min<std::size_t>(out_.size() - produced_, std::size_t{1} << 30);
      z_.next_out = out_.data() + produced_;
      z_.avail_out = static_cast<uInt>(room);
      status = deflate(&z_, last ? Z_SYNC_FLUSH : Z_NO_FLUSH);
      produced_ += room - z_.avail_out;
    } while (status == Z_OK && (z_.avail_in > 0 || z_.avail_out == 0));
    if (status != Z_OK && status != Z_BUF_ERROR) fail("PNG", "zlib failed while compressing rows");
  }

  void finish(EncodedPiece& piece) {
    out_.resize(produced_);
    piece.bytes = std::move(out_);
    piece.adler = adler_;
    piece.rawBytes = raw_;
  }

 private:
  z_stream z_{};
  std::vector<std::uint8_t> out_;
  std::size_t produced_ = 0;
  std::uint32_t adler_ = static_cast<std::uint32_t>(adler32_z(0, nullptr, 0));
  std::uint64_t raw_ = 0;
};

void put32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(v >> shift));
}

// A little-endian record of integers and byte runs, for packPieces.
class Packer {
 public:
  void number(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) bytes.push_back(static_cast<std::byte>(v >> (8 * i)));
  }
  void run(const void* data, std::size_t length) {
    number(length);
    const auto* begin = static_cast<const std::byte*>(data);
    bytes.insert(bytes.end(), begin, begin + length);
  }
  Message bytes;
};

class Unpacker {
 public:
  explicit Unpacker(const Message& m) : m_(m) {}
  std::uint64_t number() {
    need(8);
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(m_[at_ + static_cast<std::size_t>(i)]) << (8 * i);
    at_ += 8;
    return v;
  }
  int integer() {
    const auto v = static_cast<std::int64_t>(number());
    if (v < -kMaxImageSide || v > kMaxImageSide) fail("encoded pieces", "a coordinate out of range");
    return static_cast<int>(v);
  }
  template <class Out>
  void run(Out& out) {
    const std::uint64_t length = number();
    need(length);
    const auto* begin = reinterpret_cast<const typename Out::value_type*>(m_.data() + at_);
    out.assign(begin, begin + length);
    at_ += static_cast<std::size_t>(length);
  }
  bool done() const { return at_ == m_.size(); }

 private:
  void need(std::uint64_t n) const {
    if (n > m_.size() - at_) fail("encoded pieces", "the message ends inside a piece");
  }
  const Message& m_;
  std::size_t at_ = 0;
};

}  // namespace

EncodedPiece encodePngRows(const std::uint8_t* rgba, std::size_t stride, const PixelRect& rect) {
  const std::size_t rowBytes = static_cast<std::size_t>(rect.width()) * kBytesPerPixel;
  // Rows are filtered into a buffer of about 256 KiB and deflated from there: the piece's
  // scanlines are never held whole.
  const int rowsPerChunk = static_cast<int>(std::max<std::size_t>(1, (std::size_t{256} << 10) / (rowBytes + 1)));
  std::vector<std::uint8_t> chunk(static_cast<std::size_t>(rowsPerChunk) * (rowBytes + 1)), scratch;
  RowDeflater deflater(static_cast<std::size_t>(rect.height()) * (rowBytes + 1));
  for (int first = 0; first < rect.height(); first += rowsPerChunk) {
    const int rows = std::min(rowsPerChunk, rect.height() - first);
    for (int r = 0; r < rows; ++r) {
      const std::uint8_t* row = rgba + static_cast<std::size_t>(first + r) * stride;
      filterRow(row, first + r > 0 ? row - stride : nullptr, rowBytes,
                chunk.data() + static_cast<std::size_t>(r) * (rowBytes + 1), scratch);
    }
    deflater.feed(chunk.data(), static_cast<std::size_t>(rows) * (rowBytes + 1), first + rows == rect.height());
  }
  EncodedPiece piece;
  piece.rect = rect;
  piece.codec = kCodecPngRows;
  deflater.finish(piece);
  return piece;
}

std::vector<std::uint8_t> assemblePng(const PixelRect& region, std::vector<EncodedPiece> pieces) {
  std::sort(pieces.begin(), pieces.end(), [](const auto& a, const auto& b) { return a.rect.y0 < b.rect.y0; });
  int next = region.y0;
  std::uint32_t adler = static_cast<std::uint32_t>(adler32_z(0, nullptr, 0));
  std::vector<std::uint8_t> stream = {0x78, 0x9c};  // zlib: deflate, 32 KiB window, default level
  for (const auto& piece : pieces) {
    if (piece.codec != kCodecPngRows) fail("PNG pieces", "a piece is " + piece.codec + ", not PNG rows");
    if (piece.rect.x0 != region.x0 || piece.rect.width() != region.width())
      fail("PNG pieces", "a piece is not whole rows of its region");
    if (piece.rect.y0 != next)
      fail("PNG pieces", piece.rect.y0 > next ? "row " + std::to_string(next) + " is in no piece"
                                              : "row " + std::to_string(piece.rect.y0) + " is in two pieces");
    next = piece.rect.y1;
    adler = static_cast<std::uint32_t>(adler32_combine(adler, piece.adler, static_cast<z_off_t>(piece.rawBytes)));
    stream.insert(stream.end(), piece.bytes.begin(), piece.bytes.end());
  }
  if (next != region.y1) fail("PNG pieces", "row " + std::to_string(next) + " is in no piece");
  stream.push_back(0x03);  // an empty final block with fixed codes
  stream.push_back(0x00);
  put32(stream, adler);
  return writePngWith(region.width(), region.height(), [&](png_structp png) {
    constexpr std::size_t kMaxChunk = std::size_t{1} << 24;
    for (std::size_t at = 0; at < stream.size(); at += kMaxChunk)
      png_write_chunk(png, reinterpret_cast<png_const_bytep>("IDAT"), stream.data() + at,
                      std::min(kMaxChunk, stream.size() - at));
    png_write_chunk(png, reinterpret_cast<png_const_bytep>("IEND"), nullptr, 0);
  });
}

std::vector<std::uint8_t> encodePng(const Image& image, const glm::vec3& background) {
  const auto bytes = toRgba8(image, background);
  const PixelRect whole{0, 0, image.width(), image.height()};
  return assemblePng(whole, {encodePngRows(bytes.data(), static_cast<std::size_t>(image.width()) * 4, whole)});
}

Message packPieces(const std::vector<EncodedPiece>& pieces) {
  Packer out;
  out.number(pieces.size());
  for (const auto& p : pieces) {
    for (int v : {p.rect.x0, p.rect.y0, p.rect.x1, p.rect.y1, p.region})
      out.number(static_cast<std::uint64_t>(static_cast<std::int64_t>(v)));
    out.run(p.codec.data(), p.codec.size());
    out.number(p.adler);
    out.number(p.rawBytes);
    out.run(p.bytes.data(), p.bytes.size());
  }
  return std::move(out.bytes);
}

std::vector<EncodedPiece> unpackPieces(const Message& message) {
  Unpacker in(message);
  const std::uint64_t count = in.number();
  if (count > message.size()) fail("encoded pieces", "a piece count past the message");
  std::vector<EncodedPiece> pieces(static_cast<std::size_t>(count));
  for (auto& p : pieces) {
    p.rect = {in.integer(), in.integer(), in.integer(), in.integer()};
    p.region = in.integer();
    in.run(p.codec);
    p.adler = static_cast<std::uint32_t>(in.number());
    p.rawBytes = in.number();
    in.run(p.bytes);
  }
  if (!in.done()) fail("encoded pieces", "bytes after the last piece");
  return pieces;
}

}  // namespace vl3
