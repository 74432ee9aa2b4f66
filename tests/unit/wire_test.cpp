// Wire formats: the vector conversions equal the scalar rule on every input fed to both, the
// scalar rule equals IEEE binary16 and round-half-up bytes on known values, and blends match `over`.
#include "vl3/wire.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace vl3 {
namespace {

std::uint32_t bitsOf(float v) {
  std::uint32_t b;
  std::memcpy(&b, &v, 4);
  return b;
}

// Floats spread over every exponent, with ties of both formats and the specials.
std::vector<float> probeFloats() {
  std::vector<float> values = {0.0f,
                               -0.0f,
                               1.0f,
                               65504.0f,
                               65519.99f,
                               65520.0f,
                               1e30f,
                               std::numeric_limits<float>::infinity(),
                               -std::numeric_limits<float>::infinity(),
                               std::ldexp(1.0f, -24),
                               std::ldexp(1.0f, -25),
                               std::ldexp(3.0f, -25),
                               std::ldexp(1.0f, -26),
                               0.5f / 255.0f,
                               127.5f / 255.0f,
                               1.0f + std::ldexp(1.0f, -11),
                               1.0f + std::ldexp(3.0f, -11),
                               -2.0f,
                               2.0f,
                               std::nanf("")};
  std::mt19937 random(7);
  for (int i = 0; i < 200000; ++i) {
    std::uint32_t bits = random();
    float v;
    std::memcpy(&v, &bits, 4);
    values.push_back(v);
    values.push_back(std::uniform_real_distribution<float>(-0.1f, 1.1f)(random));
  }
  for (int k = 0; k < 65536; ++k) {  // every half's neighbourhood: exact, and a tie on each side
    const float exact = floatFromHalf(static_cast<std::uint16_t>(k));
    values.push_back(exact);
    values.push_back(std::nextafter(exact, 0.0f));
    values.push_back(std::nextafter(exact, 1e9f));
  }
  while (values.size() % 4) values.push_back(0.25f);
  return values;
}

const Rgba* asPixels(const std::vector<float>& v) { return reinterpret_cast<const Rgba*>(v.data()); }

TEST(Wire, HalfFollowsIeeeRoundingOnKnownValues) {
  EXPECT_EQ(halfFromFloat(1.0f), 0x3c00);
  EXPECT_EQ(halfFromFloat(65504.0f), 0x7bff);
  EXPECT_EQ(halfFromFloat(65520.0f), 0x7c00);  // the tie above the largest rounds to infinity
  EXPECT_EQ(halfFromFloat(std::ldexp(1.0f, -24)), 0x0001);
  EXPECT_EQ(halfFromFloat(std::ldexp(1.0f, -25)), 0x0000);  // tie to the even zero
  EXPECT_EQ(halfFromFloat(std::ldexp(3.0f, -25)), 0x0002);  // tie to the even two
  EXPECT_EQ(halfFromFloat(1.0f + std::ldexp(1.0f, -11)), 0x3c00);
  EXPECT_EQ(halfFromFloat(1.0f + std::ldexp(3.0f, -11)), 0x3c02);
  EXPECT_EQ(halfFromFloat(-2.0f), 0xc000);
  EXPECT_TRUE(std::isnan(floatFromHalf(halfFromFloat(std::nanf("")))));
  for (int k = 0; k < 65536; ++k) {
    const auto half = static_cast<std::uint16_t>(k);
    const float v = floatFromHalf(half);
    if (!std::isnan(v)) {
      EXPECT_EQ(halfFromFloat(v), half) << k;
    }
  }
}

TEST(Wire, BytesRoundHalfUpAndClamp) {
  EXPECT_EQ(byteFromChannel(0.5f / 255.0f), 1);
  EXPECT_EQ(byteFromChannel(-1.0f), 0);
  EXPECT_EQ(byteFromChannel(2.0f), 255);
  EXPECT_EQ(byteFromChannel(std::nanf("")), 0);
  for (int k = 0; k < 256; ++k) EXPECT_EQ(byteFromChannel(static_cast<float>(k) / 255.0f), k);
}

TEST(Wire, EncodeAndDecodeEqualTheScalarRule) {
  const auto values = probeFloats();
  const std::size_t pixels = values.size() / 4;
  std::vector<std::byte> half(pixels * wireBytesPerPixel(WireFormat::Half)),
      bytes(pixels * wireBytesPerPixel(WireFormat::Byte));
  encodeWire(asPixels(values), pixels, WireFormat::Half, half.data());
  encodeWire(asPixels(values), pixels, WireFormat::Byte, bytes.data());
  std::vector<Rgba> fromHalf(pixels), fromBytes(pixels);
  decodeWire(half.data(), pixels, WireFormat::Half, fromHalf.data());
  decodeWire(bytes.data(), pixels, WireFormat::Byte, fromBytes.data());
  const auto* halves = reinterpret_cast<const std::uint16_t*>(half.data());
  const auto* octets = reinterpret_cast<const std::uint8_t*>(bytes.data());
  int wrong = 0;
  for (std::size_t i = 0; i < values.size() && wrong < 5; ++i) {
    const float v = values[i], h = fromHalf[i / 4][static_cast<int>(i % 4)],
                b = fromBytes[i / 4][static_cast<int>(i % 4)];
    if (halves[i] != halfFromFloat(v) || bitsOf(h) != bitsOf(floatFromHalf(halfFromFloat(v))) ||
        octets[i] != byteFromChannel(v) || b != static_cast<float>(byteFromChannel(v)) / 255.0f) {
      ++wrong;
      ADD_FAILURE() << "value " << v << " (bits " << std::hex << bitsOf(v) << ")";
    }
  }
}

TEST(Wire, BlendsEqualOverOnTheDecodedPixelsBitForBit) {
  std::mt19937 random(11);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (std::size_t count : {std::size_t{0}, std::size_t{1}, std::size_t{2}, std::size_t{7}, std::size_t{1001}}) {
    std::vector<Rgba> front(count), back(count);
    for (std::size_t i = 0; i < count; ++i) {
      const float a = unit(random), b = unit(random);
      front[i] = Rgba(a * unit(random), a * unit(random), a * unit(random), a);
      back[i] = Rgba(b * unit(random), b * unit(random), b * unit(random), b);
    }
    for (WireFormat format : {WireFormat::Float32, WireFormat::Half, WireFormat::Byte}) {
      std::vector<std::byte> wire(count * wireBytesPerPixel(format));
      encodeWire(back.data(), count, format, wire.data());
      std::vector<Rgba> decoded(count), expected = front, blended = front;
      decodeWire(wire.data(), count, format, decoded.data());
      for (std::size_t i = 0; i < count; ++i) expected[i] = over(front[i], decoded[i]);
      blendUnderWire(blended.data(), wire.data(), count, format);
      for (std::size_t i = 0; i < count; ++i)
        for (int c = 0; c < 4; ++c)
          ASSERT_EQ(bitsOf(blended[i][c]), bitsOf(expected[i][c])) << wireFormatName(format) << " pixel " << i;
      std::vector<Rgba> viaCore = front;
      blendUnder(viaCore.data(), decoded.data(), count);
      for (std::size_t i = 0; i < count; ++i) ASSERT_EQ(viaCore[i], expected[i]) << i;
    }
  }
}

TEST(Wire, RoundingStaysWithinItsBoundAndRoundToPrecisionIsTheWire) {
  std::mt19937 random(3);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  Image image(64, 64);
  for (Rgba& p : image.pixels()) {
    const float a = unit(random);
    p = Rgba(a * unit(random), a * unit(random), a * unit(random), a);
  }
  for (WireFormat format : {WireFormat::Half, WireFormat::Byte}) {
    Image rounded = image;
    roundToPrecision(rounded, format);
    std::vector<std::byte> wire(image.pixelCount() * wireBytesPerPixel(format));
    encodeWire(image.pixels().data(), image.pixelCount(), format, wire.data());
    std::vector<Rgba> decoded(image.pixelCount());
    decodeWire(wire.data(), image.pixelCount(), format, decoded.data());
    double worst = 0;
    for (std::size_t i = 0; i < decoded.size(); ++i) {
      ASSERT_EQ(decoded[i], rounded.pixels()[i]);
      for (int c = 0; c < 4; ++c) worst = std::max(worst, std::abs(double(decoded[i][c]) - image.pixels()[i][c]));
    }
    // One value's rounding: half of a one-stage, one-edge bound (which adds alpha's share).
    const double bound = wireErrorBound(format, {1, 1}) / 2;
    EXPECT_LE(worst, bound + 1e-9) << wireFormatName(format);
    EXPECT_GT(worst, bound / 4) << wireFormatName(format) << ": the bound is not loose";
  }
  EXPECT_EQ(smallestWireWithin({1, 1}), WireFormat::Byte);
  EXPECT_EQ(smallestWireWithin({2, 8}), WireFormat::Half);
  EXPECT_EQ(smallestWireWithin({9, 9}), WireFormat::Float32);
  EXPECT_EQ(wireFormatNamed("rgba8"), WireFormat::Byte);
  EXPECT_FALSE(wireFormatNamed("fp16").has_value());
}

}  // namespace
}  // namespace vl3
