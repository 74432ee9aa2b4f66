// The front-to-back composite of groups of samples, one loop for the AVX2 and the AVX-512 file:
// each includes it into its own unnamed namespace, compiled for its own ISA.
#pragma once
// Included only by simd_march.cpp and simd_march_avx512.cpp (never by portable code).
#include <immintrin.h>

#include <algorithm>

#include "simd_march.hpp"

namespace vl3::tbb_backend {
namespace {

// Composites groups of `Lanes` samples from `sampleGroupAt(j0, jLast, group)` front to back
// (jLast: the run's last sample). Sample by sample, whatever the lanes, so both paths give the
// same values in the same order. Shaded: each colour lit by its lane's lightScale and lightAdd.
template <int Lanes, bool Shaded = false, class GroupSampler>
RunEnd marchGroups(const GroupSampler& sampleGroupAt, std::int64_t& first, std::int64_t last, const TableView& table,
                   float minTransmittance, RayState& state) {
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
      const float* e = table.entries + 4 * group.index[l];
      const __m128 a = _mm_loadu_ps(e), b = _mm_loadu_ps(e + 4);
      __m128 c = _mm_fmadd_ps(_mm_set1_ps(group.fraction[l]), _mm_sub_ps(b, a), a);
      if constexpr (Shaded) {  // rgb * scale + alpha * add, at most alpha; alpha kept
        const __m128 alpha = _mm_shuffle_ps(c, c, _MM_SHUFFLE(3, 3, 3, 3));
        const __m128 lit = _mm_min_ps(
            _mm_fmadd_ps(c, _mm_set1_ps(group.lightScale[l]), _mm_mul_ps(alpha, _mm_set1_ps(group.lightAdd[l]))),
            alpha);
        c = _mm_blend_ps(lit, c, 0x8);
      }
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
