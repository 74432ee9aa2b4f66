// AVX-512 group sampler: 16 samples of a ray a group. This file alone is compiled with
// -mavx512f/bw/vl/dq -mfma and is only called after a run-time CPU check (simd_layout.cpp).
#include <algorithm>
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

// The interpolated values of samples j0 .. j0 + 15 of the ray p(j) = start + j * delta
// (block-local coordinates) and their positions; false, and nothing read, where a 32-bit gather
// of narrow voxels would read past the data.
template <class T>
bool sampleValues16(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3], float j0,
                    __m512& value, __m512 p[3]) {
  __m512i index[3];
  __m512 fraction[3];
  latticePositions(start, delta, laneSamples(j0), layout.last, index, fraction, p);
  const __m512i o00 =
      _mm512_add_epi32(index[0], _mm512_add_epi32(_mm512_mullo_epi32(index[1], _mm512_set1_epi32(layout.strideY)),
                                                  _mm512_mullo_epi32(index[2], _mm512_set1_epi32(layout.strideZ))));
  const __m512i o10 = _mm512_add_epi32(o00, _mm512_set1_epi32(layout.strideY));
  const __m512i o01 = _mm512_add_epi32(o00, _mm512_set1_epi32(layout.strideZ));
  const __m512i o11 = _mm512_add_epi32(o01, _mm512_set1_epi32(layout.strideY));
  if constexpr (sizeof(T) < 4) {
    if (_mm512_cmpgt_epi32_mask(o11, _mm512_set1_epi32(static_cast<int>(layout.lastSafeOffset))) != 0) return false;
  }
  __m512 c000, c100, c010, c110, c001, c101, c011, c111;
  gatherPair(voxels, o00, c000, c100);
  gatherPair(voxels, o10, c010, c110);
  gatherPair(voxels, o01, c001, c101);
  gatherPair(voxels, o11, c011, c111);
  const __m512 c00 = lerp(c000, c100, fraction[0]), c10 = lerp(c010, c110, fraction[0]);
  const __m512 c01 = lerp(c001, c101, fraction[0]), c11 = lerp(c011, c111, fraction[0]);
  value = lerp(lerp(c00, c10, fraction[1]), lerp(c01, c11, fraction[1]), fraction[2]);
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
  template RunEnd marchMaximumRun16<T>(const T*, const SimdLayout&, const float[3], const float[3], std::int64_t&, \
                                       std::int64_t, const MarchEffects&, float&, std::int64_t&);                  \
  template RunEnd marchIsoRun16<T>(const T*, const SimdLayout&, const float[3], const float[3], std::int64_t&,     \
                                   std::int64_t, const MarchEffects&, float, float&, std::int64_t&, std::int64_t&);
VL3_SIMD_VOXEL_TYPES(VL3_INSTANTIATE)
#undef VL3_INSTANTIATE
#endif

}  // namespace vl3::tbb_backend
