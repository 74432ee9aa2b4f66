// VTK XML array payloads: base64 decoded as it is read (each '=' padding ends a segment, so
// separately and jointly encoded headers both work), block headers checked against the size
// the extent implies, and one compressed block in memory at a time.
#include "vti_arrays.hpp"

#include <algorithm>
#include <cstring>
#include <vector>

#include "vl3/error.hpp"

namespace vl3::vti {
namespace {

int base64Value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

// A byte stream over the array's payload, raw or base64.
class PayloadReader {
 public:
  PayloadReader(FileReader& in, const ArrayLocation& where, std::string what)
      : in_(in), where_(where), what_(std::move(what)) {
    in_.seek(where.start);
  }

  void read(std::byte* out, std::size_t count) {
    if (where_.format == Format::Raw) {
      in_.read(std::span<std::byte>(out, count), what_);
      return;
    }
    for (std::size_t i = 0; i < count; ++i) {
      if (next_ == have_ && !decodeQuartet())
        fail(what_, "base64 data ends after " + std::to_string(produced_) + " decoded bytes, " +
                        std::to_string(count - i) + " more were expected");
      out[i] = decoded_[next_++];
      ++produced_;
    }
  }

 private:
  bool nextChar(char& c) {
    while (true) {
      if (where_.end >= 0 && in_.position() >= where_.end) return false;
      if (!in_.readChar(c)) return false;
      if (c != ' ' && c != '\n' && c != '\r' && c != '\t') return true;
    }
  }

  bool decodeQuartet() {
    char chars[4];
    for (int i = 0; i < 4; ++i) {
      if (!nextChar(chars[i])) {
        if (i == 0) return false;
        fail(what_, "base64 data ends in the middle of a 4-character group");
      }
      if (chars[i] == '<') fail(what_, "base64 data ends early (an XML tag where data was expected)");
    }
    int padding = 0;
    std::uint32_t bits = 0;
    for (int i = 0; i < 4; ++i) {
      int value = 0;
      if (chars[i] == '=' && i >= 2) {
        ++padding;
      } else {
        value = base64Value(chars[i]);
        if (value < 0 || padding > 0)
          fail(what_, std::string("bad base64 character '") + (chars[i] >= 32 && chars[i] < 127 ? chars[i] : '?') +
                          "' at byte " + std::to_string(in_.position() - 4 + i));
      }
      bits = (bits << 6) | static_cast<std::uint32_t>(value);
    }
    decoded_[0] = static_cast<std::byte>(bits >> 16);
    decoded_[1] = static_cast<std::byte>((bits >> 8) & 0xff);
    decoded_[2] = static_cast<std::byte>(bits & 0xff);
    have_ = static_cast<std::size_t>(3 - padding);
    next_ = 0;
    return true;
  }

  FileReader& in_;
  ArrayLocation where_;
  std::string what_;
  std::byte decoded_[3]{};
  std::size_t next_ = 0, have_ = 0;
  std::int64_t produced_ = 0;
};

std::uint64_t readWord(PayloadReader& payload, const ArrayLocation& where) {
  std::byte bytes[8];
  const std::size_t size = where.header64 ? 8 : 4;
  payload.read(bytes, size);
  if (where.endian != nativeEndian()) std::reverse(bytes, bytes + size);
  if (size == 8) {
    std::uint64_t word;
    std::memcpy(&word, bytes, 8);
    return word;
  }
  std::uint32_t word;
  std::memcpy(&word, bytes, 4);
  return word;
}

// Values separated by whitespace up to the element's end (the closing tag may follow a value
// directly, so tokens are cut at the text's end, not at the next space).
void readAscii(FileReader& in, const ArrayLocation& where, ArrayDecoder& decoder, const std::string& what) {
  in.seek(where.start);
  std::string token;
  char c = 0;
  auto flush = [&] {
    if (!token.empty()) decoder.number(parseNumberField(what, "ascii value", token));
    token.clear();
  };
  while (in.position() < where.end && in.readChar(c)) {
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t')
      flush();
    else if (token.size() < 64)
      token.push_back(c);
    else
      fail(what, "ascii value '" + token.substr(0, 20) + "...' is not a number");
  }
  flush();
}

void readPlain(PayloadReader& payload, const ArrayLocation& where, ArrayDecoder& decoder, const std::string& what) {
  const std::uint64_t bytes = readWord(payload, where);
  if (bytes != static_cast<std::uint64_t>(decoder.bytesExpected()))
    fail(what, "its header says " + std::to_string(bytes) + " bytes, the extent and type need " +
                   std::to_string(decoder.bytesExpected()));
  std::vector<std::byte> chunk(
      static_cast<std::size_t>(std::clamp<std::int64_t>(decoder.bytesExpected(), 1, std::int64_t{1} << 20)));
  for (std::int64_t left = decoder.bytesExpected(); left > 0;) {
    const auto take = static_cast<std::size_t>(std::min<std::int64_t>(left, static_cast<std::int64_t>(chunk.size())));
    payload.read(chunk.data(), take);
    decoder.bytes(std::span<const std::byte>(chunk.data(), take));
    left -= static_cast<std::int64_t>(take);
  }
}

// vtkZLibDataCompressor: [blocks, block size, last block size, compressed size of each block].
void readCompressed(PayloadReader& payload, FileReader& in, const ArrayLocation& where, ArrayDecoder& decoder,
                    const std::string& what) {
  const std::uint64_t blocks = readWord(payload, where);
  const std::uint64_t blockSize = readWord(payload, where);
  const std::uint64_t lastSize = readWord(payload, where);
  const auto expected = static_cast<std::uint64_t>(decoder.bytesExpected());
  if (blockSize == 0 || blocks == 0 || blocks > expected / blockSize + 1 || lastSize > blockSize)
    fail(what, "compression header is inconsistent (" + std::to_string(blocks) + " blocks of " +
                   std::to_string(blockSize) + " bytes, last " + std::to_string(lastSize) + ")");
  const std::uint64_t total = (blocks - 1) * blockSize + (lastSize == 0 ? blockSize : lastSize);
  if (total != expected)
    fail(what, "compression header says " + std::to_string(total) + " bytes uncompressed, the extent and type need " +
                   std::to_string(expected));
  std::vector<std::uint64_t> sizes(static_cast<std::size_t>(blocks));
  for (auto& size : sizes) {
    size = readWord(payload, where);
    if (size > static_cast<std::uint64_t>(in.size()))
      fail(what, "a compressed block of " + std::to_string(size) + " bytes is larger than the file");
  }
  std::vector<std::byte> compressed, block;
  for (std::size_t b = 0; b < sizes.size(); ++b) {
    compressed.resize(static_cast<std::size_t>(sizes[b]));
    payload.read(compressed.data(), compressed.size());
    block.resize(static_cast<std::size_t>(b + 1 == sizes.size() && lastSize != 0 ? lastSize : blockSize));
    inflateBlock(compressed, block, what + " (block " + std::to_string(b + 1) + " of " + std::to_string(blocks) + ")");
    decoder.bytes(block);
  }
}

}  // namespace

void readArray(FileReader& in, const ArrayLocation& where, ArrayDecoder& decoder, const std::string& what) {
  if (where.format == Format::Ascii) {
    readAscii(in, where, decoder, what);
    return;
  }
  PayloadReader payload(in, where, what);
  if (where.compressed)
    readCompressed(payload, in, where, decoder, what);
  else
    readPlain(payload, where, decoder, what);
}

}  // namespace vl3::vti
