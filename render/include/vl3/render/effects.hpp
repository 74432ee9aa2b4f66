// Effects a scene may ask for (shading, MIP, clipping, isosurfaces, jitter, pre-integration)
// and the arithmetic every backend shares for them, templated on the precision it runs in.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <glm/glm.hpp>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "vl3/names.hpp"
#include "vl3/render/device/layout.h"
#include "vl3/render/gradients.hpp"
#include "vl3/render/sampling.hpp"
#include "vl3/render/transfer_function.hpp"
#include "vl3/renderer.hpp"

namespace vl3 {

// What a ray computes: emission-absorption compositing, the maximum value along it, or the
// first crossing of an iso value (an opaque surface).
enum class RayMode { EmissionAbsorption, MaximumIntensity, Isosurface };
inline constexpr NamedValue<RayMode> kRayModeNames[] = {{RayMode::EmissionAbsorption, "emission-absorption"},
                                                        {RayMode::MaximumIntensity, "mip"},
                                                        {RayMode::Isosurface, "isosurface"}};
const char* rayModeName(RayMode mode);

struct Light {
  glm::dvec3 direction{0.0};  // world direction toward the light; zero: a headlight (toward the eye)
  double intensity = 1.0;
};

// Blinn-Phong on the volume's gradient (gradients.hpp), lit from both sides.
struct Shading {
  bool enabled = false;
  GradientMethod gradient = GradientMethod::Auto;
  double ambient = 0.3, diffuse = 0.7, specular = 0.2, shininess = 32.0;
  double gradientThreshold = 0.0;  // data units per voxel: weaker gradients keep the unshaded colour
  std::vector<Light> lights;       // empty: one headlight
};

// The half-space the normal points into is cut away.
struct ClipPlane {
  glm::dvec3 point{0.0};
  glm::dvec3 normal{0.0, 0.0, 1.0};
};

struct Effects {
  RayMode mode = RayMode::EmissionAbsorption;
  double isoValue = 0.0;
  Shading shading;
  std::vector<ClipPlane> clipPlanes;
  std::optional<std::uint32_t> jitterSeed;
  bool preIntegrated = false;

  bool any() const;
  // Shading lights emission-absorption samples and iso hits; a maximum is never lit.
  bool needsGradient() const { return shading.enabled && mode != RayMode::MaximumIntensity; }
  // Pre-integrated segments and iso crossings read the sample before (or after) an owned one.
  bool needsNeighbourSample() const { return preIntegrated || mode == RayMode::Isosurface; }
  // Ghost layers a block needs so that every value these effects read lies in its data.
  int ghostVoxels(double stepVoxels) const;
  // Whether cells the transfer function hides may be skipped: only where a sample adds its own
  // colour alone (a maximum, a crossing or a pre-integrated segment may lie in a hidden cell).
  bool skipsHiddenCells() const { return mode == RayMode::EmissionAbsorption && !preIntegrated; }
  // Whether some effect acts on samples (all but jitter, which only moves where rays start).
  bool actsOnSamples() const {
    return mode != RayMode::EmissionAbsorption || shading.enabled || !clipPlanes.empty() || preIntegrated;
  }
  // The kernel variant these effects select, as `vl3 render --verbose` names it: "plain" or
  // the effects joined by '+' (mip, iso, shade, clip, jitter, preint).
  std::string variantName() const;
};

// The effects a render runs: params.effects when it asks for any, else null (plain rays).
inline const Effects* activeEffects(const RenderParams& params) {
  return params.effects && params.effects->any() ? params.effects : nullptr;
}

// The variant's compile-time names, as the device kernels and shaders test them: VL3_EFFECTS,
// and with it VL3_MODE (0 emission-absorption, 1 MIP, 2 isosurface), VL3_SHADE, VL3_CLIP,
// VL3_JITTER, VL3_PREINT and VL3_GRADIENT (0 central, 1 precomputed, 2 trilinear: `gradient`,
// the method chooseGradient gave); all 0 for null.
std::vector<std::pair<std::string, int>> effectDefines(const Effects* effects,
                                                       GradientMethod gradient = GradientMethod::Central);

// The per-pixel ray offset in [0, 1) of a sample, from an integer hash of seed and pixel:
// a multiple of 2^-24, so float and double backends start the same rays at the same place.
double jitterFraction(std::uint32_t seed, int x, int y);
// Moves every sample of the ray `fraction` of a step further along it (tNear with them).
void jitterRay(LatticeRay& ray, double fraction);

// The effects of one frame in a volume's global index space, for the backends.
struct EffectFrame {
  std::vector<glm::dvec4> planes;  // a sample at index position p is clipped where dot(xyz, p) > w
  std::vector<glm::dvec4> lights;  // unit world direction toward the light (zero: headlight), intensity
  glm::dvec3 spacing{1.0};         // world units per voxel, to turn index gradients into world ones
  glm::dvec3 last{0.0};            // largest index position per axis (dims - 1)
};
EffectFrame effectFrame(const Effects& effects, const Geometry& global);

template <class Real>
bool isClipped(const std::vector<glm::vec<4, Real>>& planes, const glm::vec<3, Real>& p) {
  for (const auto& plane : planes)
    if (plane.x * p.x + plane.y * p.y + plane.z * p.z > plane.w) return true;
  return false;
}

// Index-space gradient by central differences of `valueAt` one voxel either side of p, the
// taps clamped into [lo, hi] (one-sided at the volume's faces). Zero if a tap is not finite.
template <class Real, class ValueAt>
glm::vec<3, Real> centralGradient(const ValueAt& valueAt, const glm::vec<3, Real>& p, const glm::vec<3, Real>& lo,
                                  const glm::vec<3, Real>& hi) {
  glm::vec<3, Real> gradient(0);
  for (int a = 0; a < 3; ++a) {
    glm::vec<3, Real> below = p, above = p;
    below[a] = std::clamp(p[a] - Real(1), lo[a], hi[a]);
    above[a] = std::clamp(p[a] + Real(1), lo[a], hi[a]);
    const Real span = above[a] - below[a];
    if (!(span > Real(0))) continue;  // a flat axis has no gradient
    const Real difference = (valueAt(above) - valueAt(below)) / span;
    if (!std::isfinite(difference)) return glm::vec<3, Real>(0);
    gradient[a] = difference;
  }
  return gradient;
}

// Blinn-Phong of a premultiplied colour (rgb, alpha) with normal along the gradient,
// lit from both sides; `toEye` is the unit world direction back along the ray. Where the
// gradient is below the threshold the colour is returned as it is.
template <class Real>
glm::vec<3, Real> shadePremultiplied(const glm::vec<3, Real>& rgb, Real alpha, const glm::vec<3, Real>& indexGradient,
                                     const glm::vec<3, Real>& spacing, const glm::vec<3, Real>& toEye,
                                     const Shading& shading, const std::vector<glm::vec<4, Real>>& lights) {
  const Real magnitude = glm::length(indexGradient);
  if (!(magnitude > Real(0)) || magnitude < static_cast<Real>(shading.gradientThreshold)) return rgb;
  const glm::vec<3, Real> normal = glm::normalize(indexGradient / spacing);
  Real diffuse = 0, specular = 0;
  for (const auto& light : lights) {
    const glm::vec<3, Real> toLight =
        light.x == Real(0) && light.y == Real(0) && light.z == Real(0) ? toEye : glm::vec<3, Real>(light);
    const glm::vec<3, Real> halfway = glm::normalize(toLight + toEye);
    diffuse += light.w * std::abs(glm::dot(normal, toLight));
    specular += light.w * std::pow(std::abs(glm::dot(normal, halfway)), static_cast<Real>(shading.shininess));
  }
  const glm::vec<3, Real> lit =
      rgb * (static_cast<Real>(shading.ambient) + static_cast<Real>(shading.diffuse) * diffuse) +
      glm::vec<3, Real>(alpha * static_cast<Real>(shading.specular) * specular);
  return glm::min(lit, glm::vec<3, Real>(alpha));  // premultiplied colour never exceeds alpha
}

// The ray parameter j in [j0, j1] where valueAt crosses iso (values on either side of it at
// the ends), by bisection to a 2^-iterations part of the step.
template <class Real, class ValueAt>
Real refineIsoCrossing(const ValueAt& valueAt, Real j0, Real j1, Real iso, int iterations = 24) {
  const bool rising = valueAt(j0) < iso;
  for (int i = 0; i < iterations; ++i) {
    const Real middle = (j0 + j1) / Real(2);
    if ((valueAt(middle) < iso) == rising)
      j0 = middle;
    else
      j1 = middle;
  }
  return (j0 + j1) / Real(2);
}

// Whether the iso value lies between two consecutive finite samples (or on the second).
template <class Real>
bool crossesIso(Real before, Real now, Real iso) {
  return (before < iso) != (now < iso) || now == iso;
}

// The ray parameter of the first iso crossing between consecutive samples j - 1 and j of
// j = 0 .. count - 1, sample -1 being the one before the first (read from the ghost layers).
// `sampleAt(j)` is sample j's value, NaN where it is clipped, outside the volume or not finite
// (which breaks the pair); `valueAt(s)` the value at any ray parameter s, for the bisection.
template <class Real, class SampleAt, class ValueAt>
std::optional<Real> firstIsoCrossing(Real iso, std::int64_t count, const SampleAt& sampleAt, const ValueAt& valueAt) {
  Real before = sampleAt(std::int64_t{-1});
  for (std::int64_t j = 0; j < count; ++j) {
    const Real now = sampleAt(j);
    if (std::isfinite(before) && std::isfinite(now) && crossesIso(before, now, iso))
      return refineIsoCrossing<Real>(valueAt, static_cast<Real>(j - 1), static_cast<Real>(j), iso);
    before = now;
  }
  return std::nullopt;
}

// Colour and opacity of ray segments of length dt whose value runs linearly from `front`
// to `back`: size x size premultiplied RGBA entries over the transfer function's domain,
// integrated in sub-steps of at most one entry's width. Where front == back it is exactly
// the plain sample's colour and alpha.
struct PreIntegratedTable {
  int size = 0;
  double lo = 0.0, scale = 0.0;  // entry position (v - lo) * scale in [0, size - 1]
  std::vector<glm::dvec4> entries;
  std::vector<glm::vec4> floatEntries;  // the same, rounded, for the float backends
  // Summed area of the float entries that are not all zero: (size + 1)^2, row and column 0 zero.
  std::vector<std::int32_t> nonZeroArea;

  // Whether a float lookup whose front and back both lie in [vmin, vmax] can read an entry that
  // is not all zero (widened by one entry for rounding): where not, such a segment adds exactly
  // nothing.
  bool anyVisible(float vmin, float vmax) const;

  // Bilinear in (front, back) over the entries of the caller's precision; values outside the
  // domain clamp to its ends.
  template <class Real>
  glm::vec<4, Real> lookup(Real front, Real back) const {
    const auto& table = [&]() -> const std::vector<glm::vec<4, Real>>& {
      if constexpr (std::is_same_v<Real, double>)
        return entries;
      else
        return floatEntries;
    }();
    const Real last = static_cast<Real>(size - 1);
    const Real x = std::clamp((front - static_cast<Real>(lo)) * static_cast<Real>(scale), Real(0), last);
    const Real y = std::clamp((back - static_cast<Real>(lo)) * static_cast<Real>(scale), Real(0), last);
    const int i = std::min(static_cast<int>(x), size - 2), k = std::min(static_cast<int>(y), size - 2);
    const Real fx = x - static_cast<Real>(i), fy = y - static_cast<Real>(k);
    const auto at = [&](int a, int b) { return table[static_cast<std::size_t>(a) * size + b]; };
    const glm::vec<4, Real> low = at(i, k) + fx * (at(i + 1, k) - at(i, k));
    const glm::vec<4, Real> high = at(i, k + 1) + fx * (at(i + 1, k + 1) - at(i, k + 1));
    return low + fy * (high - low);
  }
};
PreIntegratedTable buildPreIntegratedTable(const TransferFunction& tf, double dt, double unitDistance, int size = 256);
// The table a render at step dt reads: segments of half a step (see preIntegratedSample),
// built once per transfer function, step and unit distance and then shared (a small
// process-wide cache: a render pays for the table only when one of those changes).
std::shared_ptr<const PreIntegratedTable> cachedPreIntegratedTable(const TransferFunction& tf, double dt,
                                                                   double unitDistance);

// What a table built for `tf` at step dt and `unitDistance` depends on, as one string: equal
// strings, equal tables (the caches' key).
std::string transferTableKey(const TransferFunction& tf, double dt, double unitDistance);

// A sample's pre-integrated colour and opacity over the step centred on it (the interval a
// plain sample stands for): the half step from the midpoint with the sample before, then the
// half step to the midpoint with the one after, the value linear in each. A non-finite
// neighbour holds the sample's value. Where all three agree it equals the plain sample.
template <class Real>
glm::vec<4, Real> preIntegratedSample(const PreIntegratedTable& table, Real before, Real value, Real after) {
  const Real front = std::isfinite(before) ? (before + value) / Real(2) : value;
  const Real back = std::isfinite(after) ? (value + after) / Real(2) : value;
  const glm::vec<4, Real> first = table.lookup(front, value), second = table.lookup(value, back);
  return first + (Real(1) - first.a) * second;
}

// The table a frame's rays read for samples at step dt: per-step colour and alpha, or for MIP
// the colour times opacity over one unit distance, and that opacity, at the ray's maximum.
SampleTable sampleTableFor(const TransferFunction& tf, double dt, double unitDistance, const Effects* effects);

// The effects' constants as the device kernels read them (device/layout.h), in global index
// space; the pre-integrated table's placement when `table` was given.
// Fails naming `backend` when the scene has more clip planes or lights than the kernels take.
device::Vl3Effects deviceEffects(const Effects& effects, const Geometry& global, const TransferFunction& tf,
                                 const PreIntegratedTable* table, const std::string& backend);

// What a device backend uploads for a render: the constants and the pre-integrated table
// (zero constants and no table when `effects` is null or has none).
struct DeviceEffectsData {
  device::Vl3Effects constants{};
  std::shared_ptr<const PreIntegratedTable> table;
  // The table's float entries, or one zero entry to bind in its place.
  const std::vector<glm::vec4>& preIntegratedEntries() const;
};
// `gradients`: the precomputed gradient volume the device reads (its scale goes to the constants).
DeviceEffectsData deviceEffectsData(const Effects* effects, const Geometry& global, const TransferFunction& tf,
                                    double dt, double unitDistance, const std::string& backend,
                                    const GradientVolume* gradients = nullptr);

// Throws vl3::Error when effects cannot be rendered as asked: MIP split into more than one
// block (the "over" compositors would blend maxima), pre-integration outside emission-absorption.
void requireEffectsFeasible(const Effects& effects, int blocks, const std::string& where);

}  // namespace vl3
