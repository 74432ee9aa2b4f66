// Reading one VTK XML DataArray's values from where the header parse found them: inline or
// appended, ascii, base64 or raw, plain or zlib-compressed blocks, into an ArrayDecoder.
#pragma once
#include <cstdint>
#include <string>

#include "vl3/io.hpp"
#include "vl3/loaders/array_decoding.hpp"

namespace vl3::vti {

enum class Format { Ascii, Base64, Raw };

// Where an array's bytes are and how they are written.
struct ArrayLocation {
  Format format = Format::Base64;
  std::int64_t start = 0;  // first byte of the inline text, or of this array's appended block
  std::int64_t end = -1;   // one past the inline text; -1 for appended data (the file's end bounds it)
  bool compressed = false;
  bool header64 = false;  // header_type="UInt64"
  Endian endian = Endian::Little;
};

// Feeds exactly decoder.bytesExpected() bytes (or the values, for ascii) of the array at
// `where` in `in` to `decoder`; every inconsistency names `what`.
void readArray(FileReader& in, const ArrayLocation& where, ArrayDecoder& decoder, const std::string& what);

}  // namespace vl3::vti
