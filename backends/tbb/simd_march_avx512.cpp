// AVX-512 group sampler: 16 samples of a ray a group. This file alone is compiled with
// -mavx512f/bw/vl/dq -mfma and is only called after a run-time CPU check (simd_layout.cpp).
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include "simd_march.hpp"

#if defined(__x86_64__)
#include "simd_groups.hpp"
#endif

namespace vl3::tbb_backend {

#if defined(__x86_64__)
namespace {

// Each lane as the AVX2 path's lane of the same sample: the same operations, in the same order
// (lerp as one fused multiply-add), so the two paths give the same bits.
inline __m512 lerp(__m512 a, __m512 b, __m512 t) { return _mm512_fmadd_ps(t, _mm512_sub_ps(b, a), a); }

// The sample indices j0 .. j0 + 15 of a group's lanes (exact: whole numbers under 2^24).
inline __m512 laneSamples(float j0) {
  return _mm512_add_ps(_mm512_set1_ps(j0), _mm512_setr_ps(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
}

// Positions p = start + j * delta: base index clamped to [0, n - 2] per axis and the fraction from it.
inline void latticePositions(const float start[3], const float delta[3], __m512 j, const std::int32_t last[3],
                             __m512i index[3], __m512 fraction[3], __m512 p[3]) {
  for (int a = 0; a < 3; ++a) {
    p[a] = _mm512_fmadd_ps(j, _mm512_set1_ps(delta[a]), _mm512_set1_ps(start[a]));
    index[a] = _mm512_min_epi32(_mm512_max_epi32(_mm512_cvttps_epi32(p[a]), _mm512_setzero_si512()),
                                _mm512_set1_epi32(last[a]));
    fraction[a] = _mm512_sub_ps(p[a], _mm512_cvtepi32_ps(index[a]));
  }
}

// Voxels o and o + 1 of 16 lanes from one 32-bit gather each (8- and 16-bit voxels).
template <class T>
inline void gatherPair(const T* voxels, __m512i offset, __m512& lo, __m512& hi) {
  static_assert(sizeof(T) <= 2);
  constexpr int shift = sizeof(T) == 1 ? 0 : 1;
  constexpr int bits = 8 * sizeof(T);
  const __m512i words = _mm512_i32gather_epi32(_mm512_slli_epi32(offset, shift), voxels, 1);
  const __m512i mask = _mm512_set1_epi32((1 << bits) - 1);
  __m512i a = _mm512_and_si512(words, mask);
  __m512i b = _mm512_and_si512(_mm512_srli_epi32(words, bits), mask);
  if constexpr (std::is_signed_v<T>) {  // sign-extend the low `bits` bits
    a = _mm512_srai_epi32(_mm512_slli_epi32(a, 32 - bits), 32 - bits);
    b = _mm512_srai_epi32(_mm512_slli_epi32(b, 32 - bits), 32 - bits);
  }
  lo = _mm512_cvtepi32_ps(a);
  hi = _mm512_cvtepi32_ps(b);
}

// Float voxels o and o + 1: two gathers of 16 (a pair gather would split into four of 8).
inline void gatherPair(const float* voxels, __m512i offset, __m512& lo, __m512& hi) {
  lo = _mm512_i32gather_ps(offset, voxels, 4);
  hi = _mm512_i32gather_ps(offset, voxels + 1, 4);
}

// Sixteen interpolated values as table positions; non-finite lanes are flagged and get a safe one.
inline void toTable(__m512 v, const TableView& table, SampleGroupOf<16>& out) {
  const __mmask16 finite = _mm512_cmp_ps_mask(_mm512_sub_ps(v, v), _mm512_setzero_ps(), _CMP_EQ_OQ);
  out.finiteMask = finite;
  __m512 x = _mm512_mul_ps(_mm512_sub_ps(v, _mm512_set1_ps(table.lo)), _mm512_set1_ps(table.scale));
  x = _mm512_min_ps(_mm512_max_ps(x, _mm512_setzero_ps()), _mm512_set1_ps(table.last));
  x = _mm512_maskz_mov_ps(finite, x);
  const __m512i i = _mm512_cvttps_epi32(x);
  _mm512_store_si512(out.index, i);
  _mm512_store_ps(out.fraction, _mm512_sub_ps(x, _mm512_cvtepi32_ps(i)));
}

// The eight corners of sixteen cells.
struct Corners16 {
  __m512 c000, c100, c010, c110, c001, c101, c011, c111;
};

inline __m512i baseOffset(const SimdLayout& layout, const __m512i index[3]) {
  return _mm512_add_epi32(index[0], _mm512_add_epi32(_mm512_mullo_epi32(index[1], _mm512_set1_epi32(layout.strideY)),
                                                     _mm512_mullo_epi32(index[2], _mm512_set1_epi32(layout.strideZ))));
}

// The corners of each lane's cell at base offset o00 (false, and nothing read, where a 32-bit
// gather of narrow voxels would read past the data).
template <class T>
inline __attribute__((always_inline)) bool gatherCell(const T* voxels, const SimdLayout& layout, __m512i o00,
                                                      Corners16& c) {
  const __m512i o10 = _mm512_add_epi32(o00, _mm512_set1_epi32(layout.strideY));
  const __m512i o01 = _mm512_add_epi32(o00, _mm512_set1_epi32(layout.strideZ));
  const __m512i o11 = _mm512_add_epi32(o01, _mm512_set1_epi32(layout.strideY));
  if constexpr (sizeof(T) < 4) {
    if (_mm512_cmpgt_epi32_mask(o11, _mm512_set1_epi32(static_cast<int>(layout.lastSafeOffset))) != 0) return false;
  }
  gatherPair(voxels, o00, c.c000, c.c100);
  gatherPair(voxels, o10, c.c010, c.c110);
  gatherPair(voxels, o01, c.c001, c.c101);
  gatherPair(voxels, o11, c.c011, c.c111);
  return true;
}

inline __m512 blendCell(const Corners16& c, const __m512 fraction[3]) {
  const __m512 c00 = lerp(c.c000, c.c100, fraction[0]), c10 = lerp(c.c010, c.c110, fraction[0]);
  const __m512 c01 = lerp(c.c001, c.c101, fraction[0]), c11 = lerp(c.c011, c.c111, fraction[0]);
  return lerp(lerp(c00, c10, fraction[1]), lerp(c01, c11, fraction[1]), fraction[2]);
}

// The interpolated values of samples j0 .. j0 + 15 of the ray p(j) = start + j * delta
// (block-local coordinates) and their positions; false, and nothing read, where a gather would
// read past the data.
template <class T>
bool sampleValues16(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3], float j0,
                    __m512& value, __m512 p[3]) {
  __m512i index[3];
  __m512 fraction[3];
  latticePositions(start, delta, laneSamples(j0), layout.last, index, fraction, p);
  Corners16 c;
  if (!gatherCell(voxels, layout, baseOffset(layout, index), c)) return false;
  value = blendCell(c, fraction);
  return true;
}

// Samples j0 .. j0 + 15 as table positions.
template <class T>
void sampleGroup16(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3], float j0,
                   const TableView& table, SampleGroupOf<16>& out) {
  __m512 value, p[3];
  out.needsScalar = !sampleValues16(voxels, layout, start, delta, j0, value, p);
  if (!out.needsScalar) toTable(value, table, out);
}

// The lanes whose positions the planes clip (the AVX2 path's clippedLanes, lane by lane).
inline __mmask16 clippedLanes16(const MarchEffects& effects, const __m512 p[3]) {
  __mmask16 clipped = 0;
  for (int i = 0; i < effects.planeCount; ++i) {
    const float* plane = effects.planes[i];
    const __m512 side =
        _mm512_fmadd_ps(p[0], _mm512_set1_ps(plane[0]),
                        _mm512_fmadd_ps(p[1], _mm512_set1_ps(plane[1]), _mm512_mul_ps(p[2], _mm512_set1_ps(plane[2]))));
    clipped |= _mm512_cmp_ps_mask(side, _mm512_set1_ps(plane[3]), _CMP_GT_OQ);
  }
  return clipped;
}

inline __mmask16 finiteLanes16(__m512 x) {
  return _mm512_cmp_ps_mask(_mm512_sub_ps(x, x), _mm512_setzero_ps(), _CMP_EQ_OQ);
}

// The stored gradients' 32-bit words of voxels o and o + 1 of sixteen lanes, one 128-bit load a
// lane (the AVX2 path's storedGradientWords).
inline void storedGradientWords(const std::int16_t* gradients, __m512i offset, __m512i words[4]) {
  alignas(64) std::int32_t at[16];
  _mm512_store_si512(at, offset);
  auto voxel = [&](int lane) {
    return _mm_loadu_si128(reinterpret_cast<const __m128i*>(gradients + 4 * static_cast<std::int64_t>(at[lane])));
  };
  __m512i t[4];  // lanes k, k + 4, k + 8 and k + 12 in the four 128-bit quarters
  for (int k = 0; k < 4; ++k)
    t[k] = _mm512_inserti32x4(
        _mm512_inserti32x4(_mm512_inserti32x4(_mm512_castsi128_si512(voxel(k)), voxel(k + 4), 1), voxel(k + 8), 2),
        voxel(k + 12), 3);
  // A 4 x 4 transpose in each quarter puts each word of the lanes in one register, in lane order.
  const __m512i first01 = _mm512_unpacklo_epi32(t[0], t[1]), second01 = _mm512_unpackhi_epi32(t[0], t[1]);
  const __m512i first23 = _mm512_unpacklo_epi32(t[2], t[3]), second23 = _mm512_unpackhi_epi32(t[2], t[3]);
  words[0] = _mm512_unpacklo_epi64(first01, first23);
  words[1] = _mm512_unpackhi_epi64(first01, first23);
  words[2] = _mm512_unpacklo_epi64(second01, second23);
  words[3] = _mm512_unpackhi_epi64(second01, second23);
}

// The AVX-512 lanes, for simd_lighting.hpp.
struct Avx512Lanes {
  using V = __m512;
  using Mask = __mmask16;
  static constexpr int kCount = 16;
  static V splat(float x) { return _mm512_set1_ps(x); }
  static V add(V a, V b) { return _mm512_add_ps(a, b); }
  static V sub(V a, V b) { return _mm512_sub_ps(a, b); }
  static V mul(V a, V b) { return _mm512_mul_ps(a, b); }
  static V fmadd(V a, V b, V c) { return _mm512_fmadd_ps(a, b, c); }
  static V lerp(V a, V b, V t) { return tbb_backend::lerp(a, b, t); }
  static V squareRoot(V a) { return _mm512_sqrt_ps(a); }
  static V divide(V a, V b) { return _mm512_div_ps(a, b); }
  static V absolute(V a) { return _mm512_abs_ps(a); }
  static Mask greater(V a, V b) { return _mm512_cmp_ps_mask(a, b, _CMP_GT_OQ); }
  static Mask atLeast(V a, V b) { return _mm512_cmp_ps_mask(a, b, _CMP_GE_OQ); }
  static Mask both(Mask a, Mask b) { return static_cast<Mask>(a & b); }
  static Mask finite(V a) { return finiteLanes16(a); }
  static V select(Mask m, V a, V otherwise) { return _mm512_mask_mov_ps(otherwise, m, a); }
  static V keep(Mask m, V a) { return _mm512_maskz_mov_ps(m, a); }
  static V load(const float* from) { return _mm512_load_ps(from); }
  static void store(float* to, V a) { _mm512_store_ps(to, a); }
  using Offsets = __m512i;
  static Offsets offsetBy(Offsets o, int d) { return _mm512_add_epi32(o, _mm512_set1_epi32(d)); }
  static void storedWords(const std::int16_t* gradients, Offsets o, Offsets words[4]) {
    storedGradientWords(gradients, o, words);
  }
  static V lowHalf(Offsets w) { return _mm512_cvtepi32_ps(_mm512_srai_epi32(_mm512_slli_epi32(w, 16), 16)); }
  static V highHalf(Offsets w) { return _mm512_cvtepi32_ps(_mm512_srai_epi32(w, 16)); }
};

}  // namespace
}  // namespace vl3::tbb_backend

#include "simd_lighting.hpp"

namespace vl3::tbb_backend {
namespace {

// Central differences one voxel either side of each lane's p, the taps clamped into the volume
// (the AVX2 path's centralGradient8); false where a tap's gathers would overrun.
template <class T>
bool centralGradient16(const T* voxels, const SimdLayout& layout, const MarchEffects& shade, const __m512 p[3],
                       __m512 g[3]) {
  __mmask16 finite = 0xffff;
  for (int a = 0; a < 3; ++a) {
    __m512 value[2], tap[2];
    for (int side = 0; side < 2; ++side) {
      __m512 q[3] = {p[0], p[1], p[2]};
      q[a] = _mm512_min_ps(
          _mm512_max_ps(_mm512_add_ps(p[a], _mm512_set1_ps(side ? 1.0f : -1.0f)), _mm512_set1_ps(shade.lo[a])),
          _mm512_set1_ps(shade.hi[a]));
      tap[side] = q[a];
      __m512i index[3];
      __m512 fraction[3];
      for (int b = 0; b < 3; ++b) {
        index[b] = _mm512_min_epi32(_mm512_max_epi32(_mm512_cvttps_epi32(q[b]), _mm512_setzero_si512()),
                                    _mm512_set1_epi32(layout.last[b]));
        fraction[b] = _mm512_sub_ps(q[b], _mm512_cvtepi32_ps(index[b]));
      }
      Corners16 c;
      if (!gatherCell(voxels, layout, baseOffset(layout, index), c)) return false;
      value[side] = blendCell(c, fraction);
    }
    const __m512 span = _mm512_sub_ps(tap[1], tap[0]);
    const __m512 difference = _mm512_div_ps(_mm512_sub_ps(value[1], value[0]), span);
    const __mmask16 spanned = _mm512_cmp_ps_mask(span, _mm512_setzero_ps(), _CMP_GT_OQ);
    finite = static_cast<__mmask16>(finite & (finiteLanes16(difference) | ~spanned));
    g[a] = _mm512_maskz_mov_ps(spanned, difference);  // a flat axis has no gradient
  }
  for (int a = 0; a < 3; ++a) g[a] = _mm512_maskz_mov_ps(finite, g[a]);  // a non-finite tap: no gradient at all
  return true;
}

// Samples j0 .. j0 + 15 with the effects (the AVX2 path's sampleEffectsGroup, lane by lane):
// clipped lanes left out, as non-finite ones, and with Shade each lane's lighting.
template <bool Shade, class T>
void sampleEffectsGroup16(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                          float j0, const TableView& table, const MarchEffects& shade, SampleGroupOf<16>& out) {
  __m512i index[3];
  __m512 fraction[3], p[3];
  latticePositions(start, delta, laneSamples(j0), layout.last, index, fraction, p);
  const __m512i o00 = baseOffset(layout, index);
  Corners16 c;
  out.needsScalar = !gatherCell(voxels, layout, o00, c);
  if (out.needsScalar) return;
  toTable(blendCell(c, fraction), table, out);
  if (shade.planeCount > 0) out.finiteMask &= ~clippedLanes16(shade, p);
  if constexpr (!Shade) return;
  // A group whose samples are all transparent adds nothing lit: no gradient, no lighting.
  const __m512i entry = _mm512_slli_epi32(_mm512_load_si512(out.index), 2);
  const __m512 alpha = lerp(_mm512_i32gather_ps(entry, table.entries + 3, 4),
                            _mm512_i32gather_ps(entry, table.entries + 7, 4), _mm512_load_ps(out.fraction));
  if (_mm512_cmp_ps_mask(alpha, _mm512_setzero_ps(), _CMP_GT_OQ) == 0) {
    _mm512_store_ps(out.lightScale, _mm512_set1_ps(1.0f));
    _mm512_store_ps(out.lightAdd, _mm512_setzero_ps());
    return;
  }
  __m512 g[3] = {_mm512_setzero_ps(), _mm512_setzero_ps(), _mm512_setzero_ps()};
  switch (shade.gradient) {
    case SimdGradient::Trilinear:
      cellGradient<Avx512Lanes>(c, fraction, g);
      break;
    case SimdGradient::Precomputed:
      storedGradient<Avx512Lanes>(layout, shade, o00, fraction, g);
      break;
    case SimdGradient::Central:
      if (!centralGradient16(voxels, layout, shade, p, g)) {
        out.needsScalar = true;
        return;
      }
      break;
  }
  lightGroup<Avx512Lanes>(shade, g, out.lightScale, out.lightAdd);
}

}  // namespace

template <class T>
RunEnd marchRun16(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                  std::int64_t& first, std::int64_t last, const TableView& table, float minTransmittance,
                  RayState& state) {
  auto sample = [&](float j0, float /*jLast*/, SampleGroupOf<16>& group) {
    sampleGroup16(voxels, layout, start, delta, j0, table, group);
  };
  auto colour = [&](const SampleGroupOf<16>& group, int l) { return tableColour(table, group, l); };
  return marchGroups<16>(sample, colour, first, last, minTransmittance, state);
}

template <class T>
RunEnd marchEffectsRun16(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                         std::int64_t& first, std::int64_t last, const TableView& table, const MarchEffects& effects,
                         float minTransmittance, RayState& state) {
  if (!effects.shade) {
    auto sample = [&](float j0, float /*jLast*/, SampleGroupOf<16>& group) {
      sampleEffectsGroup16<false>(voxels, layout, start, delta, j0, table, effects, group);
    };
    auto colour = [&](const SampleGroupOf<16>& group, int l) { return tableColour(table, group, l); };
    return marchGroups<16>(sample, colour, first, last, minTransmittance, state);
  }
  auto sample = [&](float j0, float /*jLast*/, SampleGroupOf<16>& group) {
    sampleEffectsGroup16<true>(voxels, layout, start, delta, j0, table, effects, group);
  };
  auto colour = [&](const SampleGroupOf<16>& group, int l) {
    return litColour(tableColour(table, group, l), group, l);
  };
  return marchGroups<16>(sample, colour, first, last, minTransmittance, state);
}

template <class T>
RunEnd marchMaximumRun16(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                         std::int64_t& first, std::int64_t last, const MarchEffects& effects, float& highest,
                         std::int64_t& taken) {
  __m512 best = _mm512_set1_ps(-std::numeric_limits<float>::infinity());
  RunEnd end = RunEnd::Done;
  for (; first <= last; first += 16) {
    __m512 value, p[3];
    if (!sampleValues16(voxels, layout, start, delta, static_cast<float>(first), value, p)) {
      end = RunEnd::NeedsScalar;
      break;
    }
    // Lanes past the run's end, clipped samples and non-finite values take no part.
    const int valid = static_cast<int>(std::min<std::int64_t>(16, last - first + 1));
    const auto left =
        static_cast<__mmask16>(((1u << valid) - 1u) & ~(effects.planeCount > 0 ? clippedLanes16(effects, p) : 0u));
    taken += __builtin_popcount(left);
    best = _mm512_mask_max_ps(best, left & finiteLanes16(value), best, value);
  }
  highest = std::max(highest, _mm512_reduce_max_ps(best));
  return end;
}

template <class T>
RunEnd marchIsoRun16(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                     std::int64_t& first, std::int64_t last, const MarchEffects& effects, float iso, float& before,
                     std::int64_t& hit, std::int64_t& taken) {
  const __m512 level = _mm512_set1_ps(iso);
  const __m512i previousLane = _mm512_setr_epi32(15, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14);
  for (; first <= last; first += 16) {
    __m512 value, p[3];
    if (!sampleValues16(voxels, layout, start, delta, static_cast<float>(first), value, p)) return RunEnd::NeedsScalar;
    const unsigned clipped = effects.planeCount > 0 ? clippedLanes16(effects, p) : 0u;
    // A clipped sample is no value (the scalar path's NaN): no pair with it crosses.
    const __m512 now = _mm512_mask_mov_ps(value, static_cast<__mmask16>(clipped),
                                          _mm512_set1_ps(std::numeric_limits<float>::quiet_NaN()));
    // Each lane's previous sample: the lane before, or for lane 0 the run's `before`.
    const __m512 previous = _mm512_mask_mov_ps(_mm512_permutexvar_ps(previousLane, now), 1, _mm512_set1_ps(before));
    const __mmask16 sides =
        _mm512_cmp_ps_mask(previous, level, _CMP_LT_OQ) ^ _mm512_cmp_ps_mask(now, level, _CMP_LT_OQ);
    const __mmask16 crossing =
        (sides | _mm512_cmp_ps_mask(now, level, _CMP_EQ_OQ)) & finiteLanes16(previous) & finiteLanes16(now);
    const int valid = static_cast<int>(std::min<std::int64_t>(16, last - first + 1));
    if (firstCrossing(crossing, clipped, valid, first, hit, taken)) return RunEnd::Opaque;
    alignas(64) float values[16];
    _mm512_store_ps(values, now);
    before = values[valid - 1];
  }
  return RunEnd::Done;
}

#define VL3_INSTANTIATE(T)                                                                                         \
  template RunEnd marchRun16<T>(const T*, const SimdLayout&, const float[3], const float[3], std::int64_t&,        \
                                std::int64_t, const TableView&, float, RayState&);                                 \
  template RunEnd marchEffectsRun16<T>(const T*, const SimdLayout&, const float[3], const float[3], std::int64_t&, \
                                       std::int64_t, const TableView&, const MarchEffects&, float, RayState&);     \
  template RunEnd marchMaximumRun16<T>(const T*, const SimdLayout&, const float[3], const float[3], std::int64_t&, \
                                       std::int64_t, const MarchEffects&, float&, std::int64_t&);                  \
  template RunEnd marchIsoRun16<T>(const T*, const SimdLayout&, const float[3], const float[3], std::int64_t&,     \
                                   std::int64_t, const MarchEffects&, float, float&, std::int64_t&, std::int64_t&);
VL3_SIMD_VOXEL_TYPES(VL3_INSTANTIATE)
#undef VL3_INSTANTIATE
#endif

}  // namespace vl3::tbb_backend
