// The front-to-back composite of groups of samples, one loop for the AVX2 and the AVX-512 file:
// each includes it into its own unnamed namespace, compiled for its own ISA.
#pragma once
// Included only by simd_march.cpp and simd_march_avx512.cpp (never by portable code).
#include <immintrin.h>

#include <algorithm>

#include "simd_march.hpp"

namespace vl3::tbb_backend {
namespace {

// Lane l's colour from the sample table: its entry and the next blended by its fraction.
template <int Lanes>
inline __m128 tableColour(const TableView& table, const SampleGroupOf<Lanes>& group, int l) {
  const float* e = table.entries + 4 * group.index[l];
  const __m128 a = _mm_loadu_ps(e), b = _mm_loadu_ps(e + 4);
  return _mm_fmadd_ps(_mm_set1_ps(group.fraction[l]), _mm_sub_ps(b, a), a);
}

// c lit by lane l's lightScale and lightAdd: rgb * scale + alpha * add, at most alpha; alpha kept.
template <int Lanes>
inline __m128 litColour(__m128 c, const SampleGroupOf<Lanes>& group, int l) {
  const __m128 alpha = _mm_shuffle_ps(c, c, _MM_SHUFFLE(3, 3, 3, 3));
  const __m128 lit = _mm_min_ps(
      _mm_fmadd_ps(c, _mm_set1_ps(group.lightScale[l]), _mm_mul_ps(alpha, _mm_set1_ps(group.lightAdd[l]))), alpha);
  return _mm_blend_ps(lit, c, 0x8);
}

// One segment's colour, bilinear in the table (PreIntegratedTable::lookup): entries (i, k) and
// (i, k + 1) lie side by side, so each of rows i and i + 1 is one 256-bit load.
inline __m128 segmentColour(const PreIntegratedView& table, std::int32_t index, float front, float back) {
  const float* e = table.entries + 4 * static_cast<std::int64_t>(index);
  const __m256 row = _mm256_loadu_ps(e), next = _mm256_loadu_ps(e + 4 * table.size);
  const __m256 blended = _mm256_fmadd_ps(_mm256_set1_ps(front), _mm256_sub_ps(next, row), row);
  const __m128 low = _mm256_castps256_ps128(blended), high = _mm256_extractf128_ps(blended, 1);
  return _mm_fmadd_ps(_mm_set1_ps(back), _mm_sub_ps(high, low), low);
}

// Lane l's pre-integrated colour (preIntegratedSample): its front segment over its back one.
template <int Lanes>
inline __m128 preIntegratedColour(const PreIntegratedView& table, const SampleGroupOf<Lanes>& group, int l) {
  const __m128 front = segmentColour(table, group.index[l], group.frontFraction[l], group.fraction[l]);
  const __m128 back = segmentColour(table, group.backIndex[l], group.fraction[l], group.backFraction[l]);
  const __m128 frontAlpha = _mm_shuffle_ps(front, front, _MM_SHUFFLE(3, 3, 3, 3));
  return _mm_fmadd_ps(_mm_sub_ps(_mm_set1_ps(1.0f), frontAlpha), back, front);
}

// One group of an iso run, its lanes as bits: the first lane of the run's `valid` that crosses
// (hit: its sample), or none; either way the unclipped samples up to it (or the group's) counted
// into `taken`. True on a hit.
inline bool firstCrossing(unsigned crossing, unsigned clipped, int valid, std::int64_t first, std::int64_t& hit,
                          std::int64_t& taken) {
  const unsigned inRun = (1u << valid) - 1u;
  const unsigned lanes = crossing & inRun;
  if (lanes == 0) {
    taken += __builtin_popcount(~clipped & inRun);
    return false;
  }
  const int lane = __builtin_ctz(lanes);
  taken += __builtin_popcount(~clipped & ((2u << lane) - 1u));
  hit = first + lane;
  return true;
}

// Composites groups of `Lanes` samples from `sampleGroupAt(j0, jLast, group)` front to back
// (jLast: the run's last sample), each finite lane's colour from `colourOf(group, lane)`. Sample
// by sample, whatever the lanes, so both paths give the same values in the same order.
template <int Lanes, class GroupSampler, class GroupColour>
RunEnd marchGroups(const GroupSampler& sampleGroupAt, const GroupColour& colourOf, std::int64_t& first,
                   std::int64_t last, float minTransmittance, RayState& state) {
  __m128 colour = _mm_load_ps(state.colour);
  float transmittance = state.transmittance;
  std::int64_t taken = state.taken;
  SampleGroupOf<Lanes> group;
  RunEnd end = RunEnd::Done;
  while (first <= last) {
    const int valid = static_cast<int>(std::min<std::int64_t>(Lanes, last - first + 1));
    sampleGroupAt(static_cast<float>(first), static_cast<float>(last), group);
    if (group.needsScalar) {
      end = RunEnd::NeedsScalar;
      break;
    }
    int l = 0;
    for (; l < valid; ++l) {
      if (!(group.finiteMask >> l & 1u)) continue;  // non-finite data is transparent
      const __m128 c = colourOf(group, l);
      colour = _mm_fmadd_ps(_mm_set1_ps(transmittance), c, colour);
      // T - T a, not T (1 - a): 1 - a rounds the same way at every sample of a thin medium,
      // a bias that grows with the sample count; T a rounds relative to itself.
      transmittance -= transmittance * _mm_cvtss_f32(_mm_shuffle_ps(c, c, _MM_SHUFFLE(3, 3, 3, 3)));
      ++taken;
      if (transmittance <= minTransmittance) break;
    }
    if (l < valid) {
      end = RunEnd::Opaque;
      break;
    }
    first += valid;
  }
  _mm_store_ps(state.colour, colour);
  state.transmittance = transmittance;
  state.taken = taken;
  return end;
}

}  // namespace
}  // namespace vl3::tbb_backend
