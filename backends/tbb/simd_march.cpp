// AVX2+FMA group sampler. This file alone is compiled with -mavx2 -mfma and is
// only called after a run-time CPU check, so the binary still runs on older CPUs.
#include "simd_march.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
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

// The lanes' positions p: base index clamped to [0, n - 2] per axis and the fraction from it
// (the scalar samplers' rule).
inline void cellsAt(const __m256 p[3], const std::int32_t last[3], __m256i index[3], __m256 fraction[3]) {
  for (int a = 0; a < 3; ++a) {
    index[a] = _mm256_min_epi32(_mm256_max_epi32(_mm256_cvttps_epi32(p[a]), _mm256_setzero_si256()),
                                _mm256_set1_epi32(last[a]));
    fraction[a] = _mm256_sub_ps(p[a], _mm256_cvtepi32_ps(index[a]));
  }
}

// Positions start + j * delta of the lanes' samples j, and their cells.
inline void latticePositions(const float start[3], const float delta[3], __m256 j, const std::int32_t last[3],
                             __m256i index[3], __m256 fraction[3], __m256 p[3]) {
  for (int a = 0; a < 3; ++a) p[a] = _mm256_fmadd_ps(j, _mm256_set1_ps(delta[a]), _mm256_set1_ps(start[a]));
  cellsAt(p, last, index, fraction);
}

inline void latticePositions(const float start[3], const float delta[3], __m256 j, const std::int32_t last[3],
                             __m256i index[3], __m256 fraction[3]) {
  __m256 p[3];
  latticePositions(start, delta, j, last, index, fraction, p);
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

// The eight corners of each lane's cell at base offset o00 (false, and nothing read, where a
// 32-bit gather of narrow voxels would read past the data).
template <class T>
inline __attribute__((always_inline)) bool gatherCell(const T* voxels, const SimdLayout& layout, __m256i o00,
                                                      Corners& c) {
  const __m256i o10 = _mm256_add_epi32(o00, _mm256_set1_epi32(layout.strideY));
  const __m256i o01 = _mm256_add_epi32(o00, _mm256_set1_epi32(layout.strideZ));
  const __m256i o11 = _mm256_add_epi32(o01, _mm256_set1_epi32(layout.strideY));
  if constexpr (sizeof(T) < 4) {
    const __m256i beyond = _mm256_cmpgt_epi32(o11, _mm256_set1_epi32(static_cast<int>(layout.lastSafeOffset)));
    if (_mm256_movemask_epi8(beyond) != 0) return false;
  }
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
  return true;
}

inline __m256i baseOffset(const SimdLayout& layout, const __m256i index[3]) {
  return _mm256_add_epi32(index[0], _mm256_add_epi32(_mm256_mullo_epi32(index[1], _mm256_set1_epi32(layout.strideY)),
                                                     _mm256_mullo_epi32(index[2], _mm256_set1_epi32(layout.strideZ))));
}

inline __m256 blendCell(const Corners& c, const __m256 fraction[3]) {
  const __m256 c00 = lerp(c.c000, c.c100, fraction[0]), c10 = lerp(c.c010, c.c110, fraction[0]);
  const __m256 c01 = lerp(c.c001, c.c101, fraction[0]), c11 = lerp(c.c011, c.c111, fraction[0]);
  return lerp(lerp(c00, c10, fraction[1]), lerp(c01, c11, fraction[1]), fraction[2]);
}

inline __m256 absolute(__m256 x) { return _mm256_andnot_ps(_mm256_set1_ps(-0.0f), x); }
// Lanes where x is finite, as a mask: x - x is 0 only there.
inline __m256 finiteLanes(__m256 x) { return _mm256_cmp_ps(_mm256_sub_ps(x, x), _mm256_setzero_ps(), _CMP_EQ_OQ); }

// The lanes of a bit mask (bit l: lane l) as a vector mask.
inline __m256 laneMask(unsigned bits) {
  const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  return _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(static_cast<int>(bits)), bit), bit));
}

// The stored gradients (16-bit x, y, z, 0 a voxel) of voxels o and o + 1 of eight lanes: one
// 128-bit load a lane reads both, where two 64-bit gathers of four lanes each would read one.
// Each lane's 32-bit words, one register each in lane order: o's x and y, o's z and 0, o + 1's
// x and y, its z and 0.
inline void storedGradientWords(const std::int16_t* gradients, __m256i offset, __m256i words[4]) {
  alignas(32) std::int32_t at[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(at), offset);
  auto voxel = [&](int lane) {
    return reinterpret_cast<const __m128i*>(gradients + 4 * static_cast<std::int64_t>(at[lane]));
  };
  __m256i t[4];  // lane k in the low half, lane k + 4 in the high one
  for (int k = 0; k < 4; ++k) t[k] = _mm256_loadu2_m128i(voxel(k + 4), voxel(k));
  // A 4 x 4 transpose in each half puts each word of lanes 0-3 | 4-7 in one register.
  const __m256i first01 = _mm256_unpacklo_epi32(t[0], t[1]), second01 = _mm256_unpackhi_epi32(t[0], t[1]);
  const __m256i first23 = _mm256_unpacklo_epi32(t[2], t[3]), second23 = _mm256_unpackhi_epi32(t[2], t[3]);
  words[0] = _mm256_unpacklo_epi64(first01, first23);
  words[1] = _mm256_unpackhi_epi64(first01, first23);
  words[2] = _mm256_unpacklo_epi64(second01, second23);
  words[3] = _mm256_unpackhi_epi64(second01, second23);
}

// The AVX2 lanes, for simd_lighting.hpp.
struct Avx2Lanes {
  using V = __m256;
  using Mask = __m256;
  static constexpr int kCount = 8;
  static V splat(float x) { return _mm256_set1_ps(x); }
  static V add(V a, V b) { return _mm256_add_ps(a, b); }
  static V sub(V a, V b) { return _mm256_sub_ps(a, b); }
  static V mul(V a, V b) { return _mm256_mul_ps(a, b); }
  static V fmadd(V a, V b, V c) { return _mm256_fmadd_ps(a, b, c); }
  static V lerp(V a, V b, V t) { return tbb_backend::lerp(a, b, t); }
  static V squareRoot(V a) { return _mm256_sqrt_ps(a); }
  static V divide(V a, V b) { return _mm256_div_ps(a, b); }
  static V absolute(V a) { return tbb_backend::absolute(a); }
  static Mask greater(V a, V b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
  static Mask atLeast(V a, V b) { return _mm256_cmp_ps(a, b, _CMP_GE_OQ); }
  static Mask both(Mask a, Mask b) { return _mm256_and_ps(a, b); }
  static Mask finite(V a) { return finiteLanes(a); }
  static V select(Mask m, V a, V otherwise) { return _mm256_blendv_ps(otherwise, a, m); }
  static V keep(Mask m, V a) { return _mm256_and_ps(a, m); }
  static V load(const float* from) { return _mm256_load_ps(from); }
  static void store(float* to, V a) { _mm256_store_ps(to, a); }
  using Offsets = __m256i;
  static Offsets offsetBy(Offsets o, int d) { return _mm256_add_epi32(o, _mm256_set1_epi32(d)); }
  static void storedWords(const std::int16_t* gradients, Offsets o, Offsets words[4]) {
    storedGradientWords(gradients, o, words);
  }
  static V lowHalf(Offsets w) { return _mm256_cvtepi32_ps(_mm256_srai_epi32(_mm256_slli_epi32(w, 16), 16)); }
  static V highHalf(Offsets w) { return _mm256_cvtepi32_ps(_mm256_srai_epi32(w, 16)); }
};

}  // namespace
}  // namespace vl3::tbb_backend

#include "simd_lighting.hpp"

namespace vl3::tbb_backend {
namespace {

// Central differences of the interpolant one voxel either side of each lane's p, the taps clamped
// into the volume (effects.hpp's centralGradient); false where a tap's gathers would overrun.
template <class T>
bool centralGradient8(const T* voxels, const SimdLayout& layout, const MarchEffects& shade, const __m256 p[3],
                      __m256 g[3]) {
  const __m256 every = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
  __m256 finite = every;
  for (int a = 0; a < 3; ++a) {
    __m256 value[2];
    __m256 tap[2];
    for (int side = 0; side < 2; ++side) {
      __m256 q[3] = {p[0], p[1], p[2]};
      q[a] = _mm256_min_ps(
          _mm256_max_ps(_mm256_add_ps(p[a], _mm256_set1_ps(side ? 1.0f : -1.0f)), _mm256_set1_ps(shade.lo[a])),
          _mm256_set1_ps(shade.hi[a]));
      tap[side] = q[a];
      __m256i index[3];
      __m256 fraction[3];
      cellsAt(q, layout.last, index, fraction);
      Corners c;
      if (!gatherCell(voxels, layout, baseOffset(layout, index), c)) return false;
      value[side] = blendCell(c, fraction);
    }
    const __m256 span = _mm256_sub_ps(tap[1], tap[0]);
    const __m256 difference = _mm256_div_ps(_mm256_sub_ps(value[1], value[0]), span);
    const __m256 spanned = _mm256_cmp_ps(span, _mm256_setzero_ps(), _CMP_GT_OQ);
    finite = _mm256_and_ps(finite, _mm256_or_ps(finiteLanes(difference), _mm256_andnot_ps(spanned, every)));
    g[a] = _mm256_and_ps(difference, spanned);  // a flat axis has no gradient
  }
  for (int a = 0; a < 3; ++a) g[a] = _mm256_and_ps(g[a], finite);  // a non-finite tap: no gradient at all
  return true;
}

// The lanes whose positions the planes clip, as a bit mask.
inline unsigned clippedLanes(const MarchEffects& effects, const __m256 p[3]) {
  __m256 clipped = _mm256_setzero_ps();
  for (int i = 0; i < effects.planeCount; ++i) {
    const float* plane = effects.planes[i];
    const __m256 side =
        _mm256_fmadd_ps(p[0], _mm256_set1_ps(plane[0]),
                        _mm256_fmadd_ps(p[1], _mm256_set1_ps(plane[1]), _mm256_mul_ps(p[2], _mm256_set1_ps(plane[2]))));
    clipped = _mm256_or_ps(clipped, _mm256_cmp_ps(side, _mm256_set1_ps(plane[3]), _CMP_GT_OQ));
  }
  return static_cast<unsigned>(_mm256_movemask_ps(clipped));
}

// Each lane's lighting into out.lightScale and out.lightAdd: the gradient by the scene's rule from
// the cell's corners, the stored gradients or central taps; false where a tap's gathers would overrun.
template <class T>
bool lightLanes(const T* voxels, const SimdLayout& layout, const MarchEffects& shade, const Corners& c, __m256i o00,
                const __m256 fraction[3], const __m256 p[3], SampleGroup& out) {
  __m256 g[3] = {_mm256_setzero_ps(), _mm256_setzero_ps(), _mm256_setzero_ps()};
  switch (shade.gradient) {
    case SimdGradient::Trilinear:
      cellGradient<Avx2Lanes>(c, fraction, g);
      break;
    case SimdGradient::Precomputed:
      storedGradient<Avx2Lanes>(layout, shade, o00, fraction, g);
      break;
    case SimdGradient::Central:
      if (!centralGradient8(voxels, layout, shade, p, g)) return false;
      break;
  }
  lightGroup<Avx2Lanes>(shade, g, out.lightScale, out.lightAdd);
  return true;
}

// Samples j0 .. j0 + 7 with the effects: clipped lanes left out (as non-finite ones), and with
// Shade each lane's lighting.
template <bool Shade, class T>
void sampleEffectsGroup(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3], float j0,
                        const TableView& table, const MarchEffects& shade, SampleGroup& out) {
  __m256i index[3];
  __m256 fraction[3], p[3];
  latticePositions(start, delta, laneSamples(j0), layout.last, index, fraction, p);
  const __m256i o00 = baseOffset(layout, index);
  Corners c;
  out.needsScalar = !gatherCell(voxels, layout, o00, c);
  if (out.needsScalar) return;
  toTable(blendCell(c, fraction), table.lo, table.scale, table.last, out);
  if (shade.planeCount > 0) out.finiteMask &= ~clippedLanes(shade, p);
  if constexpr (!Shade) return;
  // A group whose samples are all transparent adds nothing lit: no gradient, no lighting.
  const __m256i entry = _mm256_slli_epi32(_mm256_load_si256(reinterpret_cast<const __m256i*>(out.index)), 2);
  const __m256 alpha = lerp(_mm256_i32gather_ps(table.entries + 3, entry, 4),
                            _mm256_i32gather_ps(table.entries + 7, entry, 4), _mm256_load_ps(out.fraction));
  if (_mm256_movemask_ps(_mm256_cmp_ps(alpha, _mm256_setzero_ps(), _CMP_GT_OQ)) == 0) {
    _mm256_store_ps(out.lightScale, _mm256_set1_ps(1.0f));
    _mm256_store_ps(out.lightAdd, _mm256_setzero_ps());
    return;
  }
  if (!lightLanes(voxels, layout, shade, c, o00, fraction, p, out)) out.needsScalar = true;
}

// A group of samples as the pre-integrated march keeps it, to serve as the next group's neighbours.
struct GroupValues {
  __m256 p[3];  // the samples' own positions (the clip planes test these)
  __m256 fraction[3], value;
  __m256i o00;
  Corners c;
};

// Samples j0 .. j0 + 7 at their positions clamped into the volume, where the scalar path samples a
// sample's neighbours; false, nothing read, where a gather would overrun.
template <class T>
inline __attribute__((always_inline)) bool groupValues(const T* voxels, const SimdLayout& layout, const float start[3],
                                                       const float delta[3], const MarchEffects& effects, float j0,
                                                       GroupValues& out) {
  const __m256 j = laneSamples(j0);
  __m256 clamped[3];
  for (int a = 0; a < 3; ++a) {
    out.p[a] = _mm256_fmadd_ps(j, _mm256_set1_ps(delta[a]), _mm256_set1_ps(start[a]));
    clamped[a] = _mm256_min_ps(_mm256_max_ps(out.p[a], _mm256_set1_ps(effects.lo[a])), _mm256_set1_ps(effects.hi[a]));
  }
  __m256i index[3];
  cellsAt(clamped, layout.last, index, out.fraction);
  out.o00 = baseOffset(layout, index);
  if (!gatherCell(voxels, layout, out.o00, out.c)) return false;
  out.value = blendCell(out.c, out.fraction);
  return true;
}

// A value's place in the pre-integrated table (PreIntegratedTable::lookup): its row, at most
// size - 2, and the fraction from it.
inline void preIntegratedCoordinate(__m256 u, const PreIntegratedView& table, __m256i& row, __m256& fraction) {
  __m256 x = _mm256_mul_ps(_mm256_sub_ps(u, _mm256_set1_ps(table.lo)), _mm256_set1_ps(table.scale));
  x = _mm256_min_ps(_mm256_max_ps(x, _mm256_setzero_ps()), _mm256_set1_ps(static_cast<float>(table.size - 1)));
  row = _mm256_min_epi32(_mm256_cvttps_epi32(x), _mm256_set1_epi32(table.size - 2));
  fraction = _mm256_sub_ps(x, _mm256_cvtepi32_ps(row));
}

// The pre-integrated table's places of the samples in `now`, whose neighbours are the lanes either
// side and, past the ends, `before` (sample j0 - 1) and `after` (j0 + 8).
inline void preIntegratedPlaces(const PreIntegratedView& table, __m256 value, float before, float after,
                                SampleGroup& out) {
  const __m256 previous = _mm256_blend_ps(_mm256_permutevar8x32_ps(value, _mm256_setr_epi32(7, 0, 1, 2, 3, 4, 5, 6)),
                                          _mm256_set1_ps(before), 0x01);
  const __m256 next = _mm256_blend_ps(_mm256_permutevar8x32_ps(value, _mm256_setr_epi32(1, 2, 3, 4, 5, 6, 7, 7)),
                                      _mm256_set1_ps(after), 0x80);
  const __m256 finite = finiteLanes(value);
  out.finiteMask = static_cast<unsigned>(_mm256_movemask_ps(finite));
  // A non-finite neighbour holds the sample's value; non-finite samples get a safe place.
  const __m256 half = _mm256_set1_ps(0.5f);
  const __m256 front =
      _mm256_blendv_ps(value, _mm256_mul_ps(_mm256_add_ps(previous, value), half), finiteLanes(previous));
  const __m256 back = _mm256_blendv_ps(value, _mm256_mul_ps(_mm256_add_ps(value, next), half), finiteLanes(next));
  __m256i frontRow, valueRow, backRow;
  __m256 frontFraction, valueFraction, backFraction;
  preIntegratedCoordinate(_mm256_and_ps(front, finite), table, frontRow, frontFraction);
  preIntegratedCoordinate(_mm256_and_ps(value, finite), table, valueRow, valueFraction);
  preIntegratedCoordinate(_mm256_and_ps(back, finite), table, backRow, backFraction);
  const __m256i size = _mm256_set1_epi32(table.size);
  _mm256_store_si256(reinterpret_cast<__m256i*>(out.index),
                     _mm256_add_epi32(_mm256_mullo_epi32(frontRow, size), valueRow));
  _mm256_store_si256(reinterpret_cast<__m256i*>(out.backIndex),
                     _mm256_add_epi32(_mm256_mullo_epi32(valueRow, size), backRow));
  _mm256_store_ps(out.frontFraction, frontFraction);
  _mm256_store_ps(out.fraction, valueFraction);
  _mm256_store_ps(out.backFraction, backFraction);
}

inline float firstLane(__m256 v) { return _mm256_cvtss_f32(v); }
inline float lastLane(__m256 v) { return _mm256_cvtss_f32(_mm256_permutevar8x32_ps(v, _mm256_set1_epi32(7))); }

// marchPreIntegratedRun for shading on or off. Each group samples the one after it as well (its
// last sample's neighbour), which the next group then takes as its own.
template <bool Shade, class T>
RunEnd marchPreIntegrated(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                          std::int64_t& first, std::int64_t last, const MarchEffects& effects, float minTransmittance,
                          RayState& state) {
  GroupValues buffers[2];
  GroupValues* now = &buffers[0];
  GroupValues* ahead = &buffers[1];
  float aheadAt = -1.0f, before = 0.0f, beforeAt = -2.0f;  // the group `ahead` holds; sample beforeAt's value
  auto sample = [&](float j0, float jLast, SampleGroup& group) {
    group.needsScalar = true;
    if (aheadAt == j0)
      std::swap(now, ahead);
    else if (!groupValues(voxels, layout, start, delta, effects, j0, *now))
      return;
    if (beforeAt != j0 - 1.0f) {
      if (!groupValues(voxels, layout, start, delta, effects, j0 - 1.0f, *ahead)) return;
      before = firstLane(ahead->value);
    }
    float after = lastLane(now->value);  // a group that ends the run has no lane 7 to composite
    aheadAt = -1.0f;
    if (jLast - j0 >= 7.0f) {
      if (!groupValues(voxels, layout, start, delta, effects, j0 + 8.0f, *ahead)) return;
      aheadAt = j0 + 8.0f;
      after = firstLane(ahead->value);
    }
    preIntegratedPlaces(effects.preIntegrated, now->value, before, after, group);
    before = lastLane(now->value);
    beforeAt = j0 + 7.0f;
    if (effects.planeCount > 0) group.finiteMask &= ~clippedLanes(effects, now->p);
    if constexpr (Shade) {
      if (!lightLanes(voxels, layout, effects, now->c, now->o00, now->fraction, now->p, group)) return;
    }
    group.needsScalar = false;
  };
  auto colour = [&](const SampleGroup& group, int l) {
    const __m128 c = preIntegratedColour(effects.preIntegrated, group, l);
    if constexpr (Shade) return litColour(c, group, l);
    return c;
  };
  return marchGroups<8>(sample, colour, first, last, minTransmittance, state);
}

}  // namespace

template <class T>
void sampleGroup(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3], float j0,
                 float tableLo, float tableScale, float tableLast, SampleGroup& out) {
  __m256i index[3];
  __m256 fraction[3];
  latticePositions(start, delta, laneSamples(j0), layout.last, index, fraction);
  Corners c;
  out.needsScalar = !gatherCell(voxels, layout, baseOffset(layout, index), c);
  if (out.needsScalar) return;
  toTable(blendCell(c, fraction), tableLo, tableScale, tableLast, out);
}

template <class T>
RunEnd marchRun(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                std::int64_t& first, std::int64_t last, const TableView& table, float minTransmittance,
                RayState& state) {
  auto sample = [&](float j0, float /*jLast*/, SampleGroup& group) {
    sampleGroup(voxels, layout, start, delta, j0, table.lo, table.scale, table.last, group);
  };
  auto colour = [&](const SampleGroup& group, int l) { return tableColour(table, group, l); };
  return marchGroups<8>(sample, colour, first, last, minTransmittance, state);
}

template <class T>
RunEnd marchEffectsRun(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                       std::int64_t& first, std::int64_t last, const TableView& table, const MarchEffects& effects,
                       float minTransmittance, RayState& state) {
  if (!effects.shade) {
    auto sample = [&](float j0, float /*jLast*/, SampleGroup& group) {
      sampleEffectsGroup<false>(voxels, layout, start, delta, j0, table, effects, group);
    };
    auto colour = [&](const SampleGroup& group, int l) { return tableColour(table, group, l); };
    return marchGroups<8>(sample, colour, first, last, minTransmittance, state);
  }
  auto sample = [&](float j0, float /*jLast*/, SampleGroup& group) {
    sampleEffectsGroup<true>(voxels, layout, start, delta, j0, table, effects, group);
  };
  auto colour = [&](const SampleGroup& group, int l) { return litColour(tableColour(table, group, l), group, l); };
  return marchGroups<8>(sample, colour, first, last, minTransmittance, state);
}

template <class T>
RunEnd marchPreIntegratedRun(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                             std::int64_t& first, std::int64_t last, const MarchEffects& effects,
                             float minTransmittance, RayState& state) {
  return effects.shade
             ? marchPreIntegrated<true>(voxels, layout, start, delta, first, last, effects, minTransmittance, state)
             : marchPreIntegrated<false>(voxels, layout, start, delta, first, last, effects, minTransmittance, state);
}

template <class T>
RunEnd marchMaximumRun(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                       std::int64_t& first, std::int64_t last, const MarchEffects& effects, float& highest,
                       std::int64_t& taken) {
  const __m256 lowest = _mm256_set1_ps(-std::numeric_limits<float>::infinity());
  __m256 best = lowest;
  RunEnd end = RunEnd::Done;
  for (; first <= last; first += 8) {
    __m256i index[3];
    __m256 fraction[3], p[3];
    latticePositions(start, delta, laneSamples(static_cast<float>(first)), layout.last, index, fraction, p);
    Corners c;
    if (!gatherCell(voxels, layout, baseOffset(layout, index), c)) {
      end = RunEnd::NeedsScalar;
      break;
    }
    const __m256 v = blendCell(c, fraction);
    // Lanes past the run's end, clipped samples and non-finite values take no part.
    const int valid = static_cast<int>(std::min<std::int64_t>(8, last - first + 1));
    const unsigned left = ((1u << valid) - 1u) & ~(effects.planeCount > 0 ? clippedLanes(effects, p) : 0u);
    taken += __builtin_popcount(left);
    const __m256 counted = _mm256_and_ps(laneMask(left), finiteLanes(v));
    best = _mm256_max_ps(best, _mm256_blendv_ps(lowest, v, counted));
  }
  alignas(32) float lanes[8];
  _mm256_store_ps(lanes, best);
  for (const float lane : lanes) highest = std::max(highest, lane);
  return end;
}

template <class T>
RunEnd marchIsoRun(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                   std::int64_t& first, std::int64_t last, const MarchEffects& effects, float iso, float& before,
                   std::int64_t& hit, std::int64_t& taken) {
  const __m256 level = _mm256_set1_ps(iso);
  for (; first <= last; first += 8) {
    __m256i index[3];
    __m256 fraction[3], p[3];
    latticePositions(start, delta, laneSamples(static_cast<float>(first)), layout.last, index, fraction, p);
    Corners c;
    if (!gatherCell(voxels, layout, baseOffset(layout, index), c)) return RunEnd::NeedsScalar;
    const unsigned clipped = effects.planeCount > 0 ? clippedLanes(effects, p) : 0u;
    // A clipped sample is no value (the scalar path's NaN): no pair with it crosses.
    const __m256 now = _mm256_blendv_ps(blendCell(c, fraction), _mm256_set1_ps(std::numeric_limits<float>::quiet_NaN()),
                                        laneMask(clipped));
    // Each lane's previous sample: the lane before, or for lane 0 the run's `before`.
    const __m256 previous = _mm256_blend_ps(_mm256_permutevar8x32_ps(now, _mm256_setr_epi32(7, 0, 1, 2, 3, 4, 5, 6)),
                                            _mm256_set1_ps(before), 0x1);
    const __m256 sides =
        _mm256_xor_ps(_mm256_cmp_ps(previous, level, _CMP_LT_OQ), _mm256_cmp_ps(now, level, _CMP_LT_OQ));
    const __m256 crossing = _mm256_and_ps(_mm256_or_ps(sides, _mm256_cmp_ps(now, level, _CMP_EQ_OQ)),
                                          _mm256_and_ps(finiteLanes(previous), finiteLanes(now)));
    const int valid = static_cast<int>(std::min<std::int64_t>(8, last - first + 1));
    if (firstCrossing(static_cast<unsigned>(_mm256_movemask_ps(crossing)), clipped, valid, first, hit, taken))
      return RunEnd::Opaque;
    alignas(32) float values[8];
    _mm256_store_ps(values, now);
    before = values[valid - 1];
  }
  return RunEnd::Done;
}

RunEnd marchSparseRun(const SparseSimdLayout& layout, const float start[3], const float delta[3], std::int64_t& first,
                      std::int64_t last, const TableView& table, float minTransmittance, RayState& state) {
  auto sample = [&](float j0, float jLast, SampleGroup& group) {
    group.needsScalar = false;
    sampleSparseGroup(layout, start, delta, j0, jLast, table.lo, table.scale, table.last, group);
  };
  auto colour = [&](const SampleGroup& group, int l) { return tableColour(table, group, l); };
  return marchGroups<8>(sample, colour, first, last, minTransmittance, state);
}

#define VL3_INSTANTIATE(T)                                                                                             \
  template void sampleGroup<T>(const T*, const SimdLayout&, const float[3], const float[3], float, float, float,       \
                               float, SampleGroup&);                                                                   \
  template RunEnd marchRun<T>(const T*, const SimdLayout&, const float[3], const float[3], std::int64_t&,              \
                              std::int64_t, const TableView&, float, RayState&);                                       \
  template RunEnd marchEffectsRun<T>(const T*, const SimdLayout&, const float[3], const float[3], std::int64_t&,       \
                                     std::int64_t, const TableView&, const MarchEffects&, float, RayState&);           \
  template RunEnd marchPreIntegratedRun<T>(const T*, const SimdLayout&, const float[3], const float[3], std::int64_t&, \
                                           std::int64_t, const MarchEffects&, float, RayState&);                       \
  template RunEnd marchMaximumRun<T>(const T*, const SimdLayout&, const float[3], const float[3], std::int64_t&,       \
                                     std::int64_t, const MarchEffects&, float&, std::int64_t&);                        \
  template RunEnd marchIsoRun<T>(const T*, const SimdLayout&, const float[3], const float[3], std::int64_t&,           \
                                 std::int64_t, const MarchEffects&, float, float&, std::int64_t&, std::int64_t&);
VL3_SIMD_VOXEL_TYPES(VL3_INSTANTIATE)
#undef VL3_INSTANTIATE
#endif

}  // namespace vl3::tbb_backend
