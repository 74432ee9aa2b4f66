// Partial images on the wire between ranks: float32, half (IEEE binary16) or 8-bit
// premultiplied RGBA. Conversions run inside the send and blend loops, never as a pass.
#pragma once
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "vl3/image.hpp"

namespace vl3 {

// The wire formats are the partial precisions `vl3 bench accuracy` measures: one rounding rule.
using WireFormat = PartialPrecision;

// "float32", "half" or "rgba8" (the --wire names); nullopt for any other.
std::optional<WireFormat> wireFormatNamed(std::string_view name);
const char* wireFormatName(WireFormat format);
std::size_t wireBytesPerPixel(WireFormat format);

// `count` pixels as `format` stores them, to `out` (count * wireBytesPerPixel bytes). Half
// rounds to nearest even; rgba8 stores round(clamp(v, 0, 1) * 255), NaN as 0.
void encodeWire(const Rgba* pixels, std::size_t count, WireFormat format, std::byte* out);
void decodeWire(const std::byte* in, std::size_t count, WireFormat format, Rgba* out);
// accumulated[i] = accumulated[i] over the i-th decoded pixel: core's `over`, bit for bit.
void blendUnderWire(Rgba* accumulated, const std::byte* back, std::size_t count, WireFormat format);

// How a pixel's layers were encoded on the way: `stages` deep, `edges` encoded values in all.
struct WireEncodings {
  int stages = 0;
  int edges = 0;
};
// The largest error the encodings add to a composited channel in [0, 1] (docs/distributed.md):
// half rounds relatively (2^-11 of a value; the colour's and the alpha's over what lies behind
// sum to at most 2^-10 per stage, the layers' transmittance-weighted values adding to at most
// one), plus 2^-24 per edge for subnormals; rgba8 absolutely, 1/255 per edge.
double wireErrorBound(WireFormat format, const WireEncodings& encodings);
// What --wire auto may add: the conformance suite's 1/255 per pixel, which the backends' float
// differences (1e-5) leave almost whole.
inline constexpr double kWireErrorBudget = 1.0 / 255.0;
// The smallest format whose bound stays within kWireErrorBudget.
WireFormat smallestWireWithin(const WireEncodings& encodings);

// The IEEE binary16 rounding (nearest, ties to even) without F16C: the rule the vector path
// must equal (tests/unit/wire_test.cpp feeds both every input).
std::uint16_t halfFromFloat(float value);
float floatFromHalf(std::uint16_t half);
std::uint8_t byteFromChannel(float value);

}  // namespace vl3
