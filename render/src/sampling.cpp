// Which lattice samples fall in a box. Computed in double and from the same
// samplePosition() everywhere, so blocks never double-count or drop a sample.
#include "vl3/render/sampling.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vl3 {

double worldStep(const Geometry& geometry, double stepVoxels) { return stepVoxels * geometry.minSpacing(); }

LatticeRay toLattice(const Ray& ray, const Geometry& geometry, double dt, double tNear) {
  LatticeRay lattice;
  lattice.origin = (ray.origin - geometry.origin) / geometry.spacing;
  lattice.direction = ray.direction / geometry.spacing;
  lattice.dt = dt;
  lattice.tNear = tNear;
  return lattice;
}

namespace {

constexpr double kMargin = 1e-6;  // voxels

// The ray's parameter interval inside the box, widened by far more than rounding
// error so that it can only add candidates, which the exact test then removes.
bool candidateInterval(const LatticeRay& ray, const OwnedBox& box, double& t0, double& t1) {
  t0 = -std::numeric_limits<double>::infinity();
  t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double lo = box.lo[a] - kMargin, hi = box.hi[a] + kMargin;
    if (ray.direction[a] == 0.0) {
      if (ray.origin[a] < lo || ray.origin[a] > hi) return false;
      continue;
    }
    double ta = (lo - ray.origin[a]) / ray.direction[a];
    double tb = (hi - ray.origin[a]) / ray.direction[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  t0 = std::max(t0, ray.tNear);
  return t0 <= t1;
}

bool owned(const LatticeRay& ray, const OwnedBox& box, std::int64_t k) {
  return static_cast<double>(k) * ray.dt >= ray.tNear && box.contains(samplePosition(ray, k));
}

}  // namespace

SampleSpan ownedSpan(const LatticeRay& ray, const OwnedBox& box) {
  double t0 = 0, t1 = 0;
  if (!candidateInterval(ray, box, t0, t1)) return {};
  const auto kLo = static_cast<std::int64_t>(std::floor(t0 / ray.dt)) - 2;
  const auto kHi = static_cast<std::int64_t>(std::ceil(t1 / ray.dt)) + 2;
  // Owned samples are contiguous in k (positions are monotone in k), so find one owned
  // sample, then binary-search both ends. The middle of the candidate interval is owned
  // unless the span holds few samples; then a scan finds one.
  std::int64_t inside = kLo + (kHi - kLo) / 2;
  if (!owned(ray, box, inside)) {
    inside = -1;
    for (std::int64_t k = kLo; k <= kHi && inside < 0; ++k)
      if (owned(ray, box, k)) inside = k;
  }
  if (inside < 0) return {};
  std::int64_t lo = kLo, hi = inside;  // first owned in (lo, hi]
  while (hi - lo > 1) {
    const std::int64_t m = lo + (hi - lo) / 2;
    (owned(ray, box, m) ? hi : lo) = m;
  }
  SampleSpan span;
  span.first = hi;
  lo = inside;
  hi = kHi;  // last owned in [lo, hi)
  while (hi - lo > 1) {
    const std::int64_t m = lo + (hi - lo) / 2;
    (owned(ray, box, m) ? lo : hi) = m;
  }
  span.last = lo;
  return span;
}

}  // namespace vl3
