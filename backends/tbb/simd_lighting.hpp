// Gradients and Blinn-Phong in lanes, written once for the AVX2 (8 lanes) and the AVX-512 file
// (16): each defines its lane operations as a policy (Avx2Lanes, Avx512Lanes) and includes this.
#pragma once
// Included only by simd_march.cpp and simd_march_avx512.cpp, after their policies, into their
// unnamed namespaces: each compiles it for its own ISA, lane for lane the same operations.
#include <cmath>

#include "simd_march.hpp"

namespace vl3::tbb_backend {
namespace {

// The derivative of each lane's cell from its corners (gradients.hpp's trilinearGradient);
// zero where it is not finite.
template <class L, class Corners>
void cellGradient(const Corners& c, const typename L::V f[3], typename L::V g[3]) {
  g[0] = L::lerp(L::lerp(L::sub(c.c100, c.c000), L::sub(c.c110, c.c010), f[1]),
                 L::lerp(L::sub(c.c101, c.c001), L::sub(c.c111, c.c011), f[1]), f[2]);
  g[1] = L::lerp(L::lerp(L::sub(c.c010, c.c000), L::sub(c.c110, c.c100), f[0]),
                 L::lerp(L::sub(c.c011, c.c001), L::sub(c.c111, c.c101), f[0]), f[2]);
  g[2] = L::lerp(L::lerp(L::sub(c.c001, c.c000), L::sub(c.c101, c.c100), f[0]),
                 L::lerp(L::sub(c.c011, c.c010), L::sub(c.c111, c.c110), f[0]), f[1]);
  const auto finite = L::finite(L::add(g[0], L::add(g[1], g[2])));
  for (int a = 0; a < 3; ++a) g[a] = L::keep(finite, g[a]);
}

// The stored gradients at each lane's cell corners, blended (gradients.hpp's interpolatedGradient):
// each row of corners (x = 0 and x = 1) from L::storedWords.
template <class L>
void storedGradient(const SimdLayout& layout, const MarchEffects& shade, typename L::Offsets o00,
                    const typename L::V f[3], typename L::V g[3]) {
  using V = typename L::V;
  const int dy = layout.strideY, dz = layout.strideZ;
  const int rows[4] = {0, dy, dz, dz + dy};  // corners x + 2 y + 4 z: each row's x = 0 and x = 1
  V corner[8][3];
  for (int r = 0; r < 4; ++r) {
    typename L::Offsets words[4];  // o's x and y, o's z and 0, o + 1's x and y, its z and 0
    L::storedWords(shade.gradients, L::offsetBy(o00, rows[r]), words);
    V* low = corner[2 * r];
    V* high = corner[2 * r + 1];
    low[0] = L::lowHalf(words[0]);
    low[1] = L::highHalf(words[0]);
    low[2] = L::lowHalf(words[1]);
    high[0] = L::lowHalf(words[2]);
    high[1] = L::highHalf(words[2]);
    high[2] = L::lowHalf(words[3]);
  }
  const V scale = L::splat(shade.gradientScale);
  for (int a = 0; a < 3; ++a) {
    const V c00 = L::lerp(corner[0][a], corner[1][a], f[0]), c10 = L::lerp(corner[2][a], corner[3][a], f[0]);
    const V c01 = L::lerp(corner[4][a], corner[5][a], f[0]), c11 = L::lerp(corner[6][a], corner[7][a], f[0]);
    g[a] = L::mul(L::lerp(L::lerp(c00, c10, f[1]), L::lerp(c01, c11, f[1]), f[2]), scale);
  }
}

// Each lane to the shininess: by squaring where it is whole (a few multiplies, not a
// transcendental), else std::pow lane by lane.
template <class L>
typename L::V powerOf(typename L::V x, const MarchEffects& shade) {
  if (shade.wholeShininess >= 0) {
    typename L::V result = L::splat(1.0f), base = x;
    for (int e = shade.wholeShininess; e > 0; e >>= 1) {
      if (e & 1) result = L::mul(result, base);
      base = L::mul(base, base);
    }
    return result;
  }
  alignas(64) float lanes[L::kCount];
  L::store(lanes, x);
  for (float& lane : lanes) lane = std::pow(lane, shade.shininess);
  return L::load(lanes);
}

// Blinn-Phong in lanes (effects.hpp's shadePremultiplied): lit = min(rgb * scale + alpha * add,
// alpha); scale 1 and add 0 where the gradient is zero, not finite or below the threshold.
template <class L>
void lightGroup(const MarchEffects& shade, const typename L::V g[3], float* lightScale, float* lightAdd) {
  using V = typename L::V;
  auto length = [](const V v[3]) {
    return L::squareRoot(L::fmadd(v[0], v[0], L::fmadd(v[1], v[1], L::mul(v[2], v[2]))));
  };
  const V magnitude = length(g);
  const auto lit = L::both(L::greater(magnitude, L::splat(0.0f)), L::atLeast(magnitude, L::splat(shade.threshold)));
  V w[3];
  for (int a = 0; a < 3; ++a) w[a] = L::mul(g[a], L::splat(shade.inverseSpacing[a]));
  const V inverse = L::divide(L::splat(1.0f), length(w));
  for (auto& component : w) component = L::mul(component, inverse);
  V diffuse = L::splat(0.0f), specular = L::splat(0.0f);
  for (int i = 0; i < shade.lightCount; ++i) {
    auto dot = [&](const float d[3]) {
      return L::absolute(L::fmadd(w[0], L::splat(d[0]), L::fmadd(w[1], L::splat(d[1]), L::mul(w[2], L::splat(d[2])))));
    };
    const V intensity = L::splat(shade.intensity[i]);
    diffuse = L::fmadd(intensity, dot(shade.toLight[i]), diffuse);
    specular = L::fmadd(intensity, powerOf<L>(dot(shade.halfway[i]), shade), specular);
  }
  const V scale = L::fmadd(L::splat(shade.diffuse), diffuse, L::splat(shade.ambient));
  const V add = L::mul(L::splat(shade.specular), specular);
  L::store(lightScale, L::select(lit, scale, L::splat(1.0f)));
  L::store(lightAdd, L::keep(lit, add));
}

}  // namespace
}  // namespace vl3::tbb_backend
