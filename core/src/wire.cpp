// The wire formats' one rounding rule, scalar, and the dispatch to the AVX2/F16C loops.
// roundToPrecision (image.cpp) rounds through these, so the accuracy study measures the wire.
#include "vl3/wire.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "vl3/names.hpp"
#include "wire_simd.hpp"

namespace vl3 {
namespace {

constexpr NamedValue<WireFormat> kWireNames[] = {
    {WireFormat::Float32, "float32"}, {WireFormat::Half, "half"}, {WireFormat::Byte, "rgba8"}};

std::uint32_t bitsOf(float value) {
  std::uint32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

float floatOfBits(std::uint32_t bits) {
  float value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

// Rounds `value` >> `shift` to nearest, ties to even.
std::uint32_t roundShift(std::uint32_t value, int shift) {
  const std::uint32_t kept = value >> shift, rest = value & ((1u << shift) - 1u), half = 1u << (shift - 1);
  return kept + ((rest > half || (rest == half && (kept & 1u))) ? 1u : 0u);
}

const float* channels(const Rgba* pixels) { return &pixels[0][0]; }
float* channels(Rgba* pixels) { return &pixels[0][0]; }

}  // namespace

std::optional<WireFormat> wireFormatNamed(std::string_view name) { return valueNamed(kWireNames, name); }
const char* wireFormatName(WireFormat format) { return nameOf(kWireNames, format); }

std::size_t wireBytesPerPixel(WireFormat format) {
  switch (format) {
    case WireFormat::Float32:
      return 16;
    case WireFormat::Half:
      return 8;
    case WireFormat::Byte:
      return 4;
  }
  return 16;
}

double wireErrorBound(WireFormat format, const WireEncodings& encodings) {
  switch (format) {
    case WireFormat::Float32:
      return 0.0;
    case WireFormat::Half:
      return encodings.stages * std::ldexp(1.0, -10) + encodings.edges * std::ldexp(1.0, -24);
    case WireFormat::Byte:
      return encodings.edges / 255.0;
  }
  return 0.0;
}

WireFormat smallestWireWithin(const WireEncodings& encodings) {
  for (WireFormat format : {WireFormat::Byte, WireFormat::Half})
    if (wireErrorBound(format, encodings) <= kWireErrorBudget) return format;
  return WireFormat::Float32;
}

std::uint16_t halfFromFloat(float value) {
  const std::uint32_t bits = bitsOf(value), magnitude = bits & 0x7fffffffu;
  const auto sign = static_cast<std::uint16_t>((bits >> 16) & 0x8000u);
  if (magnitude > 0x7f800000u)  // NaN: quiet, the payload's top bits kept (as F16C does)
    return static_cast<std::uint16_t>(sign | 0x7e00u | ((magnitude >> 13) & 0x3ffu));
  if (magnitude >= 0x47800000u) return static_cast<std::uint16_t>(sign | 0x7c00u);  // >= 2^16: infinity
  if (magnitude >= 0x38800000u)  // normal in half: rebias the exponent; a carry may reach infinity
    return static_cast<std::uint16_t>(sign | roundShift(magnitude - 0x38000000u, 13));
  if (magnitude < 0x33000000u) return sign;  // below half the smallest subnormal: zero
  const std::uint32_t exponent = magnitude >> 23, significand = (magnitude & 0x7fffffu) | 0x800000u;
  return static_cast<std::uint16_t>(sign | roundShift(significand, static_cast<int>(126 - exponent)));
}

float floatFromHalf(std::uint16_t half) {
  const std::uint32_t sign = static_cast<std::uint32_t>(half & 0x8000u) << 16;
  std::uint32_t exponent = (half >> 10) & 0x1fu, significand = half & 0x3ffu;
  if (exponent == 0x1f) return floatOfBits(sign | 0x7f800000u | (significand << 13));
  if (exponent == 0) {
    if (significand == 0) return floatOfBits(sign);
    exponent = 1;  // subnormal: normalise
    while (!(significand & 0x400u)) {
      significand <<= 1;
      --exponent;
    }
    significand &= 0x3ffu;
  }
  return floatOfBits(sign | ((exponent + 112u) << 23) | (significand << 13));
}

std::uint8_t byteFromChannel(float value) {
  const float clamped = value > 0.0f ? (value < 1.0f ? value : 1.0f) : 0.0f;  // NaN -> 0
  return static_cast<std::uint8_t>(std::floor(clamped * 255.0f + 0.5f));
}

void encodeWire(const Rgba* pixels, std::size_t count, WireFormat format, std::byte* out) {
  const float* in = channels(pixels);
  const std::size_t floats = 4 * count;
  if (format == WireFormat::Float32) {
    if (floats) std::memcpy(out, in, floats * sizeof(float));
  } else if (format == WireFormat::Half) {
    auto* halves = reinterpret_cast<std::uint16_t*>(out);
    if (wire_simd::usable()) return wire_simd::toHalf(in, floats, halves);
    for (std::size_t i = 0; i < floats; ++i) halves[i] = halfFromFloat(in[i]);
  } else {
    auto* bytes = reinterpret_cast<std::uint8_t*>(out);
    if (wire_simd::usable()) return wire_simd::toByte(in, floats, bytes);
    for (std::size_t i = 0; i < floats; ++i) bytes[i] = byteFromChannel(in[i]);
  }
}

void decodeWire(const std::byte* in, std::size_t count, WireFormat format, Rgba* pixels) {
  float* out = channels(pixels);
  const std::size_t floats = 4 * count;
  if (format == WireFormat::Float32) {
    if (floats) std::memcpy(out, in, floats * sizeof(float));
  } else if (format == WireFormat::Half) {
    const auto* halves = reinterpret_cast<const std::uint16_t*>(in);
    if (wire_simd::usable()) return wire_simd::fromHalf(halves, floats, out);
    for (std::size_t i = 0; i < floats; ++i) out[i] = floatFromHalf(halves[i]);
  } else {
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(in);
    if (wire_simd::usable()) return wire_simd::fromByte(bytes, floats, out);
    for (std::size_t i = 0; i < floats; ++i) out[i] = static_cast<float>(bytes[i]) / 255.0f;
  }
}

void blendUnderWire(Rgba* accumulated, const std::byte* back, std::size_t count, WireFormat format) {
  if (wire_simd::usable()) {
    float* acc = channels(accumulated);
    if (format == WireFormat::Float32) return wire_simd::blendUnder(acc, reinterpret_cast<const float*>(back), count);
    if (format == WireFormat::Half)
      return wire_simd::blendUnderHalf(acc, reinterpret_cast<const std::uint16_t*>(back), count);
    return wire_simd::blendUnderByte(acc, reinterpret_cast<const std::uint8_t*>(back), count);
  }
  if (format == WireFormat::Float32) return blendUnder(accumulated, reinterpret_cast<const Rgba*>(back), count);
  // Decoded a chunk at a time into a buffer that stays in L1.
  constexpr std::size_t kChunk = 256;
  Rgba decoded[kChunk];
  const std::size_t stride = wireBytesPerPixel(format);
  for (std::size_t i = 0; i < count; i += kChunk) {
    const std::size_t n = std::min(kChunk, count - i);
    decodeWire(back + i * stride, n, format, decoded);
    blendUnder(accumulated + i, decoded, n);
  }
}

}  // namespace vl3
