// The gradient a shaded sample is lit by, three ways a scene may choose (central differences,
// a precomputed gradient volume, the trilinear cell's own derivative), and the choice of `auto`.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <glm/glm.hpp>
#include <string>
#include <vector>

#include "vl3/names.hpp"
#include "vl3/timing.hpp"
#include "vl3/volume.hpp"

namespace vl3 {

// effects.shading.gradient. Central: differences of the interpolant one voxel either side (six
// more samples). Precomputed: those differences at the voxels, kept as 16-bit integers and
// blended like the data (8 bytes a voxel, built once per volume). Trilinear: the derivative of
// the sample's own cell (its eight corners, no more reads; constant across a cell face's
// normal, so facets show). Auto: precomputed where it fits the backend's memory, else central.
enum class GradientMethod { Auto, Central, Precomputed, Trilinear };
inline constexpr NamedValue<GradientMethod> kGradientMethodNames[] = {{GradientMethod::Auto, "auto"},
                                                                      {GradientMethod::Central, "central"},
                                                                      {GradientMethod::Precomputed, "precomputed"},
                                                                      {GradientMethod::Trilinear, "trilinear"}};
const char* gradientMethodName(GradientMethod method);

// The cell whose corners a position's trilinear interpolant blends, on the lattice [lo, hi]:
// its first corner, the fractions in it and the step to its far corner per axis (0 on a flat
// axis, which has one corner).
template <class Real>
struct LatticeCell {
  glm::vec<3, Real> base, fraction, step;
};

template <class Real>
LatticeCell<Real> latticeCell(const glm::vec<3, Real>& p, const glm::vec<3, Real>& lo, const glm::vec<3, Real>& hi) {
  LatticeCell<Real> cell{lo, glm::vec<3, Real>(0), glm::vec<3, Real>(0)};
  for (int a = 0; a < 3; ++a) {
    if (!(hi[a] > lo[a])) continue;
    cell.base[a] = std::clamp(std::floor(p[a]), lo[a], hi[a] - Real(1));
    cell.fraction[a] = std::clamp(p[a] - cell.base[a], Real(0), Real(1));
    cell.step[a] = Real(1);
  }
  return cell;
}

// The index-space gradient of the trilinear interpolant in p's cell, from `valueAt` at its
// eight corners. Zero if a corner is not finite.
template <class Real, class ValueAt>
glm::vec<3, Real> trilinearGradient(const ValueAt& valueAt, const glm::vec<3, Real>& p, const glm::vec<3, Real>& lo,
                                    const glm::vec<3, Real>& hi) {
  const LatticeCell<Real> cell = latticeCell(p, lo, hi);
  Real c[2][2][2];  // [z][y][x]
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 2; ++x) {
        const glm::vec<3, Real> corner = cell.base + glm::vec<3, Real>(x, y, z) * cell.step;
        c[z][y][x] = valueAt(corner);
        if (!std::isfinite(c[z][y][x])) return glm::vec<3, Real>(0);
      }
  const Real fx = cell.fraction.x, fy = cell.fraction.y, fz = cell.fraction.z;
  const auto lerp = [](Real a, Real b, Real t) { return a + t * (b - a); };
  const Real gx = lerp(lerp(c[0][0][1] - c[0][0][0], c[0][1][1] - c[0][1][0], fy),
                       lerp(c[1][0][1] - c[1][0][0], c[1][1][1] - c[1][1][0], fy), fz);
  const Real gy = lerp(lerp(c[0][1][0] - c[0][0][0], c[0][1][1] - c[0][0][1], fx),
                       lerp(c[1][1][0] - c[1][0][0], c[1][1][1] - c[1][0][1], fx), fz);
  const Real gz = lerp(lerp(c[1][0][0] - c[0][0][0], c[1][0][1] - c[0][0][1], fx),
                       lerp(c[1][1][0] - c[0][1][0], c[1][1][1] - c[0][1][1], fx), fy);
  return {gx, gy, gz};
}

// A block's gradients at its voxels: central differences with the taps clamped into the volume
// (and into the block's data, which the ghost layers make the same wherever a sample reads),
// as 16-bit integers x, y, z and a zero (one aligned 8-byte read a voxel). A voxel beside a
// non-finite one gets a zero gradient.
struct GradientVolume {
  Index3 dataLo{0};  // global index of the first voxel, as the block's data
  Index3 dims{0};
  double scale = 0.0;  // index-space gradient per integer step (the largest component / 32767)
  std::vector<std::int16_t> components;

  std::uint64_t bytes() const { return components.size() * sizeof(std::int16_t); }
  // The gradients of the voxels from global index lo, `dims` of them (a device's brick).
  GradientVolume subBox(const Index3& lo, const Index3& dims) const;
  // The stored gradient at block-local voxel (x, y, z), in index-space units.
  template <class Real>
  glm::vec<3, Real> at(std::int64_t x, std::int64_t y, std::int64_t z) const {
    const std::int16_t* g = &components[4 * static_cast<std::size_t>(x + dims.x * (y + dims.y * z))];
    const auto s = static_cast<Real>(scale);
    return {static_cast<Real>(g[0]) * s, static_cast<Real>(g[1]) * s, static_cast<Real>(g[2]) * s};
  }
};
inline constexpr std::uint64_t kGradientBytesPerVoxel = 4 * sizeof(std::int16_t);
std::uint64_t gradientVolumeBytes(const Index3& dims);
// `data` is a block's voxels (dense) starting at global index dataLo of the volume `global`.
GradientVolume buildGradientVolume(const Volume& data, const Index3& dataLo, const Geometry& global);

// The precomputed gradient at p: the stored gradients at p's cell corners blended with the
// interpolant's weights. `gradientAt(corner)` reads the voxel at a corner position.
template <class Real, class GradientAt>
glm::vec<3, Real> interpolatedGradient(const GradientAt& gradientAt, const glm::vec<3, Real>& p,
                                       const glm::vec<3, Real>& lo, const glm::vec<3, Real>& hi) {
  const LatticeCell<Real> cell = latticeCell(p, lo, hi);
  glm::vec<3, Real> c[2][2][2];
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 2; ++x) c[z][y][x] = gradientAt(cell.base + glm::vec<3, Real>(x, y, z) * cell.step);
  const glm::vec<3, Real> f = cell.fraction;
  const auto lerp = [](const glm::vec<3, Real>& a, const glm::vec<3, Real>& b, Real t) { return a + t * (b - a); };
  return lerp(lerp(lerp(c[0][0][0], c[0][0][1], f.x), lerp(c[0][1][0], c[0][1][1], f.x), f.y),
              lerp(lerp(c[1][0][0], c[1][0][1], f.x), lerp(c[1][1][0], c[1][1][1], f.x), f.y), f.z);
}

// The method a render takes: `asked`, or for auto precomputed when the block is dense and its
// gradient volume takes at most budgetBytes (a backend's share of its memory), else central.
// Throws vl3::Error naming effects.shading.gradient for precomputed on a sparse block.
GradientMethod chooseGradient(GradientMethod asked, const Volume& data, std::uint64_t budgetBytes);
// A quarter of this host's physical memory: the budget of the backends whose gradient volume
// lives in host memory.
std::uint64_t hostGradientBudget();

// A backend's gradient volume, built when a shaded frame first asks for it after newVolume()
// and kept until the next. Each shaded frame counts gradient_<method> (1) and gradient_bytes
// (what the gradient volume holds, 0 without one); the frame that builds it counts
// gradient_build_seconds.
class GradientVolumes {
 public:
  // The volume for a frame that takes `method` (null unless precomputed), built on the first
  // such frame of a volume and kept.
  const GradientVolume* prepare(GradientMethod method, const Volume& data, const Index3& dataLo, const Geometry& global,
                                StageTimer& timer);
  void newVolume() { volume_ = {}; }

 private:
  GradientVolume volume_;  // empty until a precomputed frame
};

}  // namespace vl3
