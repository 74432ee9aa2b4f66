// AVX2 + F16C loops for the wire formats and the blend. This file alone is built with
// -mavx2 -mf16c and runs only after usable(); no FMA, so each lane rounds as core's `over`.
#include "wire_simd.hpp"

#include <cstdlib>
#include <cstring>

#include "vl3/wire.hpp"

#if defined(__AVX2__) && defined(__F16C__)
#include <cpuid.h>
#include <immintrin.h>
#define VL3_WIRE_SIMD 1
#endif

namespace vl3::wire_simd {

#if VL3_WIRE_SIMD

bool usable() {
  static const bool use = [] {
    const char* isa = std::getenv("VL3_WIRE_ISA");
    if (isa && std::strcmp(isa, "scalar") == 0) return false;
    // F16C from CPUID leaf 1 (ECX bit 29): clang's __builtin_cpu_supports does not know it.
    unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
    const bool f16c = __get_cpuid(1, &eax, &ebx, &ecx, &edx) && (ecx & (1u << 29));
    return __builtin_cpu_supports("avx2") && f16c;
  }();
  return use;
}

namespace {

// Two RGBA pixels: acc + (1 - acc.a) * back, each product and sum rounded on its own.
inline __m256 under(__m256 acc, __m256 back) {
  const __m256 alpha = _mm256_permute_ps(acc, 0xff);
  return _mm256_add_ps(acc, _mm256_mul_ps(_mm256_sub_ps(_mm256_set1_ps(1.0f), alpha), back));
}

inline __m256i bytesOf(__m256 values) {
  const __m256 clamped = _mm256_min_ps(_mm256_max_ps(values, _mm256_setzero_ps()), _mm256_set1_ps(1.0f));
  // max(NaN, 0) is 0; floor(x * 255 + 0.5) as the scalar rule
  const __m256 scaled =
      _mm256_floor_ps(_mm256_add_ps(_mm256_mul_ps(clamped, _mm256_set1_ps(255.0f)), _mm256_set1_ps(0.5f)));
  return _mm256_cvtps_epi32(scaled);
}

inline __m256 fromBytes8(const std::uint8_t* in) {
  const __m128i eight = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(in));
  return _mm256_div_ps(_mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(eight)), _mm256_set1_ps(255.0f));
}

inline __m256 fromHalves8(const std::uint16_t* in) {
  return _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(in)));
}

}  // namespace

void toHalf(const float* in, std::size_t floats, std::uint16_t* out) {
  std::size_t i = 0;
  for (; i + 8 <= floats; i += 8)
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i),
                     _mm256_cvtps_ph(_mm256_loadu_ps(in + i), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC));
  for (; i < floats; ++i) out[i] = halfFromFloat(in[i]);
}

void fromHalf(const std::uint16_t* in, std::size_t floats, float* out) {
  std::size_t i = 0;
  for (; i + 8 <= floats; i += 8) _mm256_storeu_ps(out + i, fromHalves8(in + i));
  for (; i < floats; ++i) out[i] = floatFromHalf(in[i]);
}

void toByte(const float* in, std::size_t floats, std::uint8_t* out) {
  std::size_t i = 0;
  for (; i + 16 <= floats; i += 16) {
    const __m256i low = bytesOf(_mm256_loadu_ps(in + i)), high = bytesOf(_mm256_loadu_ps(in + i + 8));
    // 16 int32 -> 16 uint8; packs work within 128-bit lanes, so restore the order after.
    const __m256i words = _mm256_permute4x64_epi64(_mm256_packus_epi32(low, high), 0xd8);
    const __m128i packed = _mm_packus_epi16(_mm256_castsi256_si128(words), _mm256_extracti128_si256(words, 1));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), packed);
  }
  for (; i < floats; ++i) out[i] = byteFromChannel(in[i]);
}

void fromByte(const std::uint8_t* in, std::size_t floats, float* out) {
  std::size_t i = 0;
  for (; i + 8 <= floats; i += 8) _mm256_storeu_ps(out + i, fromBytes8(in + i));
  for (; i < floats; ++i) out[i] = static_cast<float>(in[i]) / 255.0f;
}

void blendUnder(float* accumulated, const float* back, std::size_t pixels) {
  std::size_t p = 0;
  for (; p + 2 <= pixels; p += 2)
    _mm256_storeu_ps(accumulated + 4 * p, under(_mm256_loadu_ps(accumulated + 4 * p), _mm256_loadu_ps(back + 4 * p)));
  if (p < pixels) {
    const __m128 acc = _mm_loadu_ps(accumulated + 4 * p), alpha = _mm_permute_ps(acc, 0xff);
    _mm_storeu_ps(accumulated + 4 * p,
                  _mm_add_ps(acc, _mm_mul_ps(_mm_sub_ps(_mm_set1_ps(1.0f), alpha), _mm_loadu_ps(back + 4 * p))));
  }
}

namespace {

inline __m256 twoPixels(const std::uint16_t* in) { return fromHalves8(in); }
inline __m256 twoPixels(const std::uint8_t* in) { return fromBytes8(in); }
inline void decodeOne(const std::uint16_t* in, float* out) { fromHalf(in, 4, out); }
inline void decodeOne(const std::uint8_t* in, float* out) { fromByte(in, 4, out); }

// Decoded two pixels at a time in registers; an odd last pixel through a small buffer.
template <class Channel>
void blendUnderEncoded(float* accumulated, const Channel* back, std::size_t pixels) {
  std::size_t p = 0;
  for (; p + 2 <= pixels; p += 2)
    _mm256_storeu_ps(accumulated + 4 * p, under(_mm256_loadu_ps(accumulated + 4 * p), twoPixels(back + 4 * p)));
  if (p < pixels) {
    float decoded[4];
    decodeOne(back + 4 * p, decoded);
    blendUnder(accumulated + 4 * p, decoded, 1);
  }
}

}  // namespace

void blendUnderHalf(float* accumulated, const std::uint16_t* back, std::size_t pixels) {
  blendUnderEncoded(accumulated, back, pixels);
}

void blendUnderByte(float* accumulated, const std::uint8_t* back, std::size_t pixels) {
  blendUnderEncoded(accumulated, back, pixels);
}

#else  // not x86-64 with AVX2: the scalar rule everywhere

bool usable() { return false; }
void toHalf(const float*, std::size_t, std::uint16_t*) {}
void fromHalf(const std::uint16_t*, std::size_t, float*) {}
void toByte(const float*, std::size_t, std::uint8_t*) {}
void fromByte(const std::uint8_t*, std::size_t, float*) {}
void blendUnder(float*, const float*, std::size_t) {}
void blendUnderHalf(float*, const std::uint16_t*, std::size_t) {}
void blendUnderByte(float*, const std::uint8_t*, std::size_t) {}

#endif

}  // namespace vl3::wire_simd
