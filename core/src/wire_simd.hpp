// The wire conversions and the blend on AVX2 with F16C (wire_simd.cpp, built for it alone),
// used only after wireSimdUsable(); each equals the scalar rule in wire.cpp bit for bit.
#pragma once
#include <cstddef>
#include <cstdint>

namespace vl3::wire_simd {

// True when the CPU has AVX2 and F16C and VL3_WIRE_ISA is not "scalar".
bool usable();

// `floats` floats (a multiple of 8 or not: the tail is done one by one).
void toHalf(const float* in, std::size_t floats, std::uint16_t* out);
void fromHalf(const std::uint16_t* in, std::size_t floats, float* out);
void toByte(const float* in, std::size_t floats, std::uint8_t* out);
void fromByte(const std::uint8_t* in, std::size_t floats, float* out);
// RGBA pixels: accumulated = accumulated over back.
void blendUnder(float* accumulated, const float* back, std::size_t pixels);
void blendUnderHalf(float* accumulated, const std::uint16_t* back, std::size_t pixels);
void blendUnderByte(float* accumulated, const std::uint8_t* back, std::size_t pixels);

}  // namespace vl3::wire_simd
