// AVX2+FMA group sampler. This file alone is compiled with -mavx2 -mfma and is
// only called after a run-time CPU check, so the binary still runs on older CPUs.
#include "simd_march.hpp"

#include <algorithm>
#include <type_traits>

#if defined(__x86_64__)
#include "simd_groups.hpp"
#endif

namespace vl3::tbb_backend {

#if defined(__x86_64__)
namespace {

struct Corners {
  __m256 c000, c100, c010, c110, c001, c101, c011, c111;
};

// Float voxels o and o + 1 of eight lanes as one 64-bit element each: two gathers of four
// elements where two 32-bit gathers would read eight each (about 2% of a frame here).
// Lanes whose `lanes` mask is off read nothing and give 0 (a sparse field's constant pages).
class FloatPairGather {
 public:
  // Lanes 0 1 4 5 go to the first gather and 2 3 6 7 to the second, so that the per-128-bit
  // shuffles that split pairs into lo and hi give the lanes back in order.
  // Every lane on: the dense path and all-brick groups build no mask (a few ops a group).
  explicit FloatPairGather(__m256i offset)
      : firstLanes_(_mm256_castsi256_pd(_mm256_set1_epi32(-1))), secondLanes_(firstLanes_) {
    const __m256i split = _mm256_permutevar8x32_epi32(offset, laneOrder());
    first_ = _mm256_castsi256_si128(split);
    second_ = _mm256_extracti128_si256(split, 1);
  }
  FloatPairGather(__m256i offset, __m256i lanes) : FloatPairGather(offset) {
    const __m256i splitLanes = _mm256_permutevar8x32_epi32(lanes, laneOrder());
    firstLanes_ = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm256_castsi256_si128(splitLanes)));
    secondLanes_ = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm256_extracti128_si256(splitLanes, 1)));
  }

  void operator()(const float* base, __m256& lo, __m256& hi) const {
    const auto* pairs = reinterpret_cast<const double*>(base);
    const __m256d zero = _mm256_setzero_pd();
    const __m256 a = _mm256_castpd_ps(_mm256_mask_i32gather_pd(zero, pairs, first_, firstLanes_, 4));
    const __m256 b = _mm256_castpd_ps(_mm256_mask_i32gather_pd(zero, pairs, second_, secondLanes_, 4));
    lo = _mm256_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0));
    hi = _mm256_shuffle_ps(a, b, _MM_SHUFFLE(3, 1, 3, 1));
  }

 private:
  static __m256i laneOrder() { return _mm256_setr_epi32(0, 1, 4, 5, 2, 3, 6, 7); }

  __m256d firstLanes_, secondLanes_;
  __m128i first_, second_;
};

// Paired loads: for 8- and 16-bit voxels one 32-bit gather at voxel o holds voxels o and o + 1
// (float voxels take FloatPairGather).
template <class T>
inline void gatherPair(const T* voxels, __m256i offset, __m256& lo, __m256& hi) {
  static_assert(sizeof(T) <= 2);
  constexpr int shift = sizeof(T) == 1 ? 0 : 1;
  constexpr int bits = 8 * sizeof(T);
  const __m256i words =
      _mm256_i32gather_epi32(reinterpret_cast<const int*>(voxels), _mm256_slli_epi32(offset, shift), 1);
  const __m256i mask = _mm256_set1_epi32((1 << bits) - 1);
  __m256i a = _mm256_and_si256(words, mask);
  __m256i b = _mm256_and_si256(_mm256_srli_epi32(words, bits), mask);
  if constexpr (std::is_signed_v<T>) {  // sign-extend the low `bits` bits
    a = _mm256_srai_epi32(_mm256_slli_epi32(a, 32 - bits), 32 - bits);
    b = _mm256_srai_epi32(_mm256_slli_epi32(b, 32 - bits), 32 - bits);
  }
  lo = _mm256_cvtepi32_ps(a);
  hi = _mm256_cvtepi32_ps(b);
}

inline __m256 lerp(__m256 a, __m256 b, __m256 t) { return _mm256_fmadd_ps(t, _mm256_sub_ps(b, a), a); }

// The sample indices j0 .. j0 + 7 of a group's lanes.
inline __m256 laneSamples(float j0) {
  return _mm256_add_ps(_mm256_set1_ps(j0), _mm256_setr_ps(0, 1, 2, 3, 4, 5, 6, 7));
}

// Positions start + j * delta of the lanes' samples j: base index clamped to [0, n - 2] per
// axis and the fraction from it (the scalar samplers' rule).
inline void latticePositions(const float start[3], const float delta[3], __m256 j, const std::int32_t last[3],
                             __m256i index[3], __m256 fraction[3]) {
  for (int a = 0; a < 3; ++a) {
    const __m256 p = _mm256_fmadd_ps(j, _mm256_set1_ps(delta[a]), _mm256_set1_ps(start[a]));
    index[a] =
        _mm256_min_epi32(_mm256_max_epi32(_mm256_cvttps_epi32(p), _mm256_setzero_si256()), _mm256_set1_epi32(last[a]));
    fraction[a] = _mm256_sub_ps(p, _mm256_cvtepi32_ps(index[a]));
  }
}

// Eight interpolated values as table positions; non-finite lanes are flagged and get a safe one.
inline void toTable(__m256 v, float tableLo, float tableScale, float tableLast, SampleGroup& out) {
  // Finite lanes: v - v is 0 only for finite v.
  const __m256 finite = _mm256_cmp_ps(_mm256_sub_ps(v, v), _mm256_setzero_ps(), _CMP_EQ_OQ);
  out.finiteMask = static_cast<unsigned>(_mm256_movemask_ps(finite));
  __m256 x = _mm256_mul_ps(_mm256_sub_ps(v, _mm256_set1_ps(tableLo)), _mm256_set1_ps(tableScale));
  x = _mm256_min_ps(_mm256_max_ps(x, _mm256_setzero_ps()), _mm256_set1_ps(tableLast));
  x = _mm256_and_ps(x, finite);
  const __m256i i = _mm256_cvttps_epi32(x);
  _mm256_store_si256(reinterpret_cast<__m256i*>(out.index), i);
  _mm256_store_ps(out.fraction, _mm256_sub_ps(x, _mm256_cvtepi32_ps(i)));
}

// Samples j0 .. j0 + 7 of a sparse field: each lane finds its page and reads its brick's
// eight corners, or, in a constant page, reads nothing and takes the page's value.
// Lanes past the run's last sample `jLast` sample it again: their values are dropped, and
// where they would reach into the skipped page beyond, the group stays in bricks.
void sampleSparseGroup(const SparseSimdLayout& layout, const float start[3], const float delta[3], float j0,
                       float jLast, float tableLo, float tableScale, float tableLast, SampleGroup& out) {
  __m256i index[3];
  __m256 fraction[3];
  latticePositions(start, delta, _mm256_min_ps(laneSamples(j0), _mm256_set1_ps(jLast)), layout.last, index, fraction);
  constexpr int side = 9, dy = side, dz = side * side;
  // x + 9 y + 81 z of the global base index; the page's offset takes its corner's share off.
  const __m256i local =
      _mm256_add_epi32(index[0], _mm256_add_epi32(_mm256_mullo_epi32(index[1], _mm256_set1_epi32(dy)),
                                                  _mm256_mullo_epi32(index[2], _mm256_set1_epi32(dz))));
  const __m256i page = _mm256_add_epi32(
      _mm256_srli_epi32(index[0], 3),
      _mm256_add_epi32(_mm256_mullo_epi32(_mm256_srli_epi32(index[1], 3), _mm256_set1_epi32(layout.pagesX)),
                       _mm256_mullo_epi32(_mm256_srli_epi32(index[2], 3), _mm256_set1_epi32(layout.pagesXY))));
  const __m256i brick = _mm256_i32gather_epi32(layout.pageOffset.data(), page, 4);
  const __m256i inBrick = _mm256_cmpgt_epi32(brick, _mm256_set1_epi32(kConstantPage));
  const int bricked = _mm256_movemask_epi8(inBrick);
  const __m256i o = _mm256_add_epi32(brick, local);
  auto interpolate = [&](const FloatPairGather& pairs) {
    auto row = [&](int offset) {
      __m256 lo, hi;
      pairs(layout.bricks + offset, lo, hi);
      return lerp(lo, hi, fraction[0]);
    };
    const __m256 c00 = row(0), c10 = row(dy), c01 = row(dz), c11 = row(dz + dy);
    return lerp(lerp(c00, c10, fraction[1]), lerp(c01, c11, fraction[1]), fraction[2]);
  };
  // Every lane in a brick (95% of groups on smoke.vdb): no lane mask to build, no constants.
  if (bricked == -1) return toTable(interpolate(FloatPairGather(o)), tableLo, tableScale, tableLast, out);
  const __m256 constant = _mm256_i32gather_ps(layout.pageValue, page, 4);
  if (bricked == 0) return toTable(constant, tableLo, tableScale, tableLast, out);
  // Constant lanes read nothing, then take their page's value exactly.
  const __m256 v = _mm256_blendv_ps(constant, interpolate(FloatPairGather(o, inBrick)), _mm256_castsi256_ps(inBrick));
  toTable(v, tableLo, tableScale, tableLast, out);
}

}  // namespace

template <class T>
void sampleGroup(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3], float j0,
                 float tableLo, float tableScale, float tableLast, SampleGroup& out) {
  __m256i index[3];
  __m256 fraction[3];
  latticePositions(start, delta, laneSamples(j0), layout.last, index, fraction);
  const __m256i o00 =
      _mm256_add_epi32(index[0], _mm256_add_epi32(_mm256_mullo_epi32(index[1], _mm256_set1_epi32(layout.strideY)),
                                                  _mm256_mullo_epi32(index[2], _mm256_set1_epi32(layout.strideZ))));
  const __m256i o10 = _mm256_add_epi32(o00, _mm256_set1_epi32(layout.strideY));
  const __m256i o01 = _mm256_add_epi32(o00, _mm256_set1_epi32(layout.strideZ));
  const __m256i o11 = _mm256_add_epi32(o01, _mm256_set1_epi32(layout.strideY));
  if constexpr (sizeof(T) < 4) {
    const __m256i beyond = _mm256_cmpgt_epi32(o11, _mm256_set1_epi32(static_cast<int>(layout.lastSafeOffset)));
    if (_mm256_movemask_epi8(beyond) != 0) {
      out.needsScalar = true;
      return;
    }
  }
  out.needsScalar = false;
  Corners c;
  if constexpr (std::is_same_v<T, float>) {  // one lane split, four rows at their strides
    const FloatPairGather pairs(o00);
    pairs(voxels, c.c000, c.c100);
    pairs(voxels + layout.strideY, c.c010, c.c110);
    pairs(voxels + layout.strideZ, c.c001, c.c101);
    pairs(voxels + layout.strideY + layout.strideZ, c.c011, c.c111);
  } else {
    gatherPair(voxels, o00, c.c000, c.c100);
    gatherPair(voxels, o10, c.c010, c.c110);
    gatherPair(voxels, o01, c.c001, c.c101);
    gatherPair(voxels, o11, c.c011, c.c111);
  }
  const __m256 c00 = lerp(c.c000, c.c100, fraction[0]), c10 = lerp(c.c010, c.c110, fraction[0]);
  const __m256 c01 = lerp(c.c001, c.c101, fraction[0]), c11 = lerp(c.c011, c.c111, fraction[0]);
  const __m256 v = lerp(lerp(c00, c10, fraction[1]), lerp(c01, c11, fraction[1]), fraction[2]);
  toTable(v, tableLo, tableScale, tableLast, out);
}

template <class T>
RunEnd marchRun(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                std::int64_t& first, std::int64_t last, const TableView& table, float minTransmittance,
                RayState& state) {
  auto sample = [&](float j0, float /*jLast*/, SampleGroup& group) {
    sampleGroup(voxels, layout, start, delta, j0, table.lo, table.scale, table.last, group);
  };
  return marchGroups<8>(sample, first, last, table, minTransmittance, state);
}

RunEnd marchSparseRun(const SparseSimdLayout& layout, const float start[3], const float delta[3], std::int64_t& first,
                      std::int64_t last, const TableView& table, float minTransmittance, RayState& state) {
  auto sample = [&](float j0, float jLast, SampleGroup& group) {
    group.needsScalar = false;
    sampleSparseGroup(layout, start, delta, j0, jLast, table.lo, table.scale, table.last, group);
  };
  return marchGroups<8>(sample, first, last, table, minTransmittance, state);
}

#define VL3_INSTANTIATE(T)                                                                                       \
  template void sampleGroup<T>(const T*, const SimdLayout&, const float[3], const float[3], float, float, float, \
                               float, SampleGroup&);                                                             \
  template RunEnd marchRun<T>(const T*, const SimdLayout&, const float[3], const float[3], std::int64_t&,        \
                              std::int64_t, const TableView&, float, RayState&);
VL3_SIMD_VOXEL_TYPES(VL3_INSTANTIATE)
#undef VL3_INSTANTIATE
#endif

}  // namespace vl3::tbb_backend
