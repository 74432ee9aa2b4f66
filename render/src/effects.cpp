// The scene's effects: the variant they select, and the tables and per-frame
// constants every backend builds them from.
#include "vl3/render/effects.hpp"

#include <algorithm>
#include <deque>
#include <iomanip>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "vl3/error.hpp"

namespace vl3 {

const char* rayModeName(RayMode mode) { return nameOf(kRayModeNames, mode); }

bool Effects::any() const { return actsOnSamples() || jitterSeed.has_value(); }

int Effects::ghostVoxels(double stepVoxels) const {
  int ghost = 1;  // trilinear interpolation's upper neighbour
  if (needsGradient()) ghost += 1;
  if (needsNeighbourSample()) ghost += static_cast<int>(std::ceil(stepVoxels));
  return ghost;
}

std::string Effects::variantName() const {
  std::string name;
  auto add = [&](bool on, const char* part) {
    if (!on) return;
    if (!name.empty()) name += '+';
    name += part;
  };
  add(mode == RayMode::MaximumIntensity, "mip");
  add(mode == RayMode::Isosurface, "iso");
  add(shading.enabled, "shade");
  add(!clipPlanes.empty(), "clip");
  add(jitterSeed.has_value(), "jitter");
  add(preIntegrated, "preint");
  return name.empty() ? "plain" : name;
}

double jitterFraction(std::uint32_t seed, int x, int y) {
  // A 32-bit integer mix (xorshift-multiply rounds) of seed and pixel; its top 24 bits.
  std::uint32_t h =
      seed * 0x9e3779b9u ^ static_cast<std::uint32_t>(x) * 0x85ebca6bu ^ static_cast<std::uint32_t>(y) * 0xc2b2ae35u;
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return static_cast<double>(h >> 8) * (1.0 / 16777216.0);
}

void jitterRay(LatticeRay& ray, double fraction) {
  const double shift = fraction * ray.dt;
  ray.origin += shift * ray.direction;
  ray.tNear -= shift;
}

EffectFrame effectFrame(const Effects& effects, const Geometry& global) {
  EffectFrame frame;
  frame.spacing = global.spacing;
  frame.last = glm::dvec3(global.dims - Index3(1));
  // World point x = origin + spacing * p: dot(n, x - point) > 0 is dot(n * spacing, p) > dot(n, point - origin).
  for (const ClipPlane& plane : effects.clipPlanes)
    frame.planes.emplace_back(plane.normal * global.spacing, glm::dot(plane.normal, plane.point - global.origin));
  if (effects.shading.enabled) {
    if (effects.shading.lights.empty()) frame.lights.emplace_back(0.0, 0.0, 0.0, 1.0);
    for (const Light& light : effects.shading.lights) {
      const glm::dvec3 toLight = glm::length(light.direction) > 0.0 ? glm::normalize(light.direction) : glm::dvec3(0.0);
      frame.lights.emplace_back(toLight, light.intensity);
    }
  }
  return frame;
}

PreIntegratedTable buildPreIntegratedTable(const TransferFunction& tf, double dt, double unitDistance, int size) {
  PreIntegratedTable table;
  table.size = size;
  table.lo = tf.domainMin();
  const double hi = tf.domainMax() > table.lo ? tf.domainMax() : table.lo + 1.0;
  table.scale = (size - 1) / (hi - table.lo);
  // The transfer function tabulated four times finer than the table, read linearly.
  const int fine = 4 * (size - 1) + 1;
  std::vector<double> extinction(static_cast<std::size_t>(fine));
  std::vector<glm::dvec3> colour(static_cast<std::size_t>(fine));
  for (int i = 0; i < fine; ++i) {
    const double v = table.lo + (hi - table.lo) * i / (fine - 1);
    extinction[static_cast<std::size_t>(i)] = tf.extinction(v, unitDistance);
    colour[static_cast<std::size_t>(i)] = tf.color(v);
  }
  auto sampleAt = [&](double position, double length) {  // position in fine entries
    const int i = std::min(static_cast<int>(position), fine - 2);
    const double f = position - i;
    const auto k = static_cast<std::size_t>(i);
    const bool opaque = std::isinf(extinction[k]) || std::isinf(extinction[k + 1]);  // opacity 1
    const double sigma = opaque ? 0.0 : extinction[k] + f * (extinction[k + 1] - extinction[k]);
    const double alpha = opaque ? 1.0 : -std::expm1(-sigma * length);
    return glm::dvec4((colour[k] + f * (colour[k + 1] - colour[k])) * alpha, alpha);
  };
  table.entries.resize(static_cast<std::size_t>(size) * static_cast<std::size_t>(size));
  for (int front = 0; front < size; ++front)
    for (int back = 0; back < size; ++back) {
      const int steps = 1 + std::abs(back - front);
      const double from = 4.0 * front, to = 4.0 * back;
      glm::dvec3 rgb(0.0);
      double transmittance = 1.0;
      for (int m = 0; m < steps; ++m) {
        // Where front == back the single sub-step is the plain sample itself.
        const double position = steps == 1 ? from : from + (to - from) * (m + 0.5) / steps;
        const glm::dvec4 c = sampleAt(position, dt / steps);
        rgb += transmittance * glm::dvec3(c);
        transmittance -= transmittance * c.a;
      }
      table.entries[static_cast<std::size_t>(front) * size + back] = glm::dvec4(rgb, 1.0 - transmittance);
    }
  table.floatEntries.assign(table.entries.begin(), table.entries.end());
  const auto side = static_cast<std::size_t>(size) + 1;
  table.nonZeroArea.assign(side * side, 0);
  for (std::size_t front = 0; front < static_cast<std::size_t>(size); ++front)
    for (std::size_t back = 0; back < static_cast<std::size_t>(size); ++back) {
      const bool visible = table.floatEntries[front * static_cast<std::size_t>(size) + back] != glm::vec4(0.0f);
      table.nonZeroArea[(front + 1) * side + back + 1] =
          (visible ? 1 : 0) + table.nonZeroArea[front * side + back + 1] +
          table.nonZeroArea[(front + 1) * side + back] - table.nonZeroArea[front * side + back];
    }
  return table;
}

bool PreIntegratedTable::anyVisible(float vmin, float vmax) const {
  // The rows lookup() reads, as it computes them in float, widened by one either side.
  const auto last = static_cast<float>(size - 1);
  auto row = [&](float v) {
    const float x = std::clamp((v - static_cast<float>(lo)) * static_cast<float>(scale), 0.0f, last);
    return std::min(static_cast<int>(x), size - 2);
  };
  const auto first = static_cast<std::size_t>(std::max(0, row(vmin) - 1));
  const auto end = static_cast<std::size_t>(std::min(size - 1, row(vmax) + 2)) + 1;  // one past the last
  const auto side = static_cast<std::size_t>(size) + 1;
  const auto area = [&](std::size_t a, std::size_t b) { return nonZeroArea[a * side + b]; };
  return area(end, end) - area(first, end) - area(end, first) + area(first, first) > 0;
}

std::string transferTableKey(const TransferFunction& tf, double dt, double unitDistance) {
  std::ostringstream key;
  key << std::setprecision(17) << dt << " " << unitDistance << " " << tf.toJson().dump();
  return key.str();
}

std::shared_ptr<const PreIntegratedTable> cachedPreIntegratedTable(const TransferFunction& tf, double dt,
                                                                   double unitDistance) {
  struct Entry {
    std::string key;
    std::shared_ptr<const PreIntegratedTable> table;
  };
  static std::mutex mutex;
  static std::deque<Entry> recent;  // the last few tables (blocks and frames of one scene share one)
  const std::string key = transferTableKey(tf, dt, unitDistance);
  std::lock_guard<std::mutex> lock(mutex);
  for (const Entry& entry : recent)
    if (entry.key == key) return entry.table;
  auto table = std::make_shared<const PreIntegratedTable>(buildPreIntegratedTable(tf, dt / 2.0, unitDistance));
  recent.push_front({key, table});
  if (recent.size() > 4) recent.pop_back();
  return table;
}

SampleTable sampleTableFor(const TransferFunction& tf, double dt, double unitDistance, const Effects* effects) {
  // One unit distance's alpha is the transfer function's opacity itself.
  if (effects && effects->mode == RayMode::MaximumIntensity) return buildSampleTable(tf, unitDistance, unitDistance);
  return buildSampleTable(tf, dt, unitDistance);
}

std::vector<std::pair<std::string, int>> effectDefines(const Effects* effects, GradientMethod gradient) {
  const Effects none;
  const Effects& e = effects ? *effects : none;
  const int mode = e.mode == RayMode::MaximumIntensity ? 1 : e.mode == RayMode::Isosurface ? 2 : 0;
  return {{"VL3_EFFECTS", effects && effects->any() ? 1 : 0},
          {"VL3_MODE", mode},
          {"VL3_SHADE", e.shading.enabled ? 1 : 0},
          {"VL3_CLIP", e.clipPlanes.empty() ? 0 : 1},
          {"VL3_JITTER", e.jitterSeed ? 1 : 0},
          {"VL3_PREINT", e.preIntegrated ? 1 : 0},
          {"VL3_GRADIENT", !e.shading.enabled                        ? 0
                           : gradient == GradientMethod::Precomputed ? 1
                           : gradient == GradientMethod::Trilinear   ? 2
                                                                     : 0}};
}

device::Vl3Effects deviceEffects(const Effects& effects, const Geometry& global, const TransferFunction& tf,
                                 const PreIntegratedTable* table, const std::string& backend) {
  const EffectFrame frame = effectFrame(effects, global);
  if (frame.planes.size() > VL3_MAX_PLANES || frame.lights.size() > VL3_MAX_LIGHTS)
    fail(backend, "the kernels take at most " + std::to_string(VL3_MAX_PLANES) + " clip planes and " +
                      std::to_string(VL3_MAX_LIGHTS) + " lights; the scene has " + std::to_string(frame.planes.size()) +
                      " and " + std::to_string(frame.lights.size()));
  device::Vl3Effects fx{};
  for (std::size_t i = 0; i < frame.planes.size(); ++i)
    for (int c = 0; c < 4; ++c) fx.planes[i][c] = static_cast<float>(frame.planes[i][c]);
  for (std::size_t i = 0; i < frame.lights.size(); ++i)
    for (int c = 0; c < 4; ++c) fx.lights[i][c] = static_cast<float>(frame.lights[i][c]);
  fx.planeCount = static_cast<std::int32_t>(frame.planes.size());
  fx.lightCount = static_cast<std::int32_t>(frame.lights.size());
  const glm::dvec3 isoColour = tf.color(effects.isoValue);
  for (int a = 0; a < 3; ++a) {
    fx.spacing[a] = static_cast<float>(frame.spacing[a]);
    fx.last[a] = static_cast<float>(frame.last[a]);
    fx.isoColour[a] = static_cast<float>(isoColour[a]);
  }
  const Shading& shading = effects.shading;
  fx.ambient = static_cast<float>(shading.ambient);
  fx.diffuse = static_cast<float>(shading.diffuse);
  fx.specular = static_cast<float>(shading.specular);
  fx.shininess = static_cast<float>(shading.shininess);
  fx.wholeShininess = shading.shininess == std::floor(shading.shininess) && shading.shininess <= 1024.0
                          ? static_cast<std::int32_t>(shading.shininess)
                          : -1;
  fx.gradientThreshold = static_cast<float>(shading.gradientThreshold);
  fx.iso = static_cast<float>(effects.isoValue);
  fx.jitterSeed = static_cast<std::int32_t>(effects.jitterSeed.value_or(0));
  if (table) {
    fx.preLo = static_cast<float>(table->lo);
    fx.preScale = static_cast<float>(table->scale);
    fx.preSize = table->size;
  }
  return fx;
}

DeviceEffectsData deviceEffectsData(const Effects* effects, const Geometry& global, const TransferFunction& tf,
                                    double dt, double unitDistance, const std::string& backend,
                                    const GradientVolume* gradients) {
  DeviceEffectsData data;
  if (!effects || !effects->any()) return data;
  if (effects->preIntegrated) data.table = cachedPreIntegratedTable(tf, dt, unitDistance);
  data.constants = deviceEffects(*effects, global, tf, data.table.get(), backend);
  if (gradients) data.constants.gradientScale = static_cast<float>(gradients->scale);
  return data;
}

const std::vector<glm::vec4>& DeviceEffectsData::preIntegratedEntries() const {
  static const std::vector<glm::vec4> placeholder(1, glm::vec4(0.0f));
  return table ? table->floatEntries : placeholder;
}

void requireEffectsFeasible(const Effects& effects, int blocks, const std::string& where) {
  if (effects.mode == RayMode::MaximumIntensity && blocks > 1)
    fail(where, "maximum-intensity projection runs on one block and one rank only (asked for " +
                    std::to_string(blocks) +
                    "): the compositors blend partial images with 'over', which does not combine maxima");
}

}  // namespace vl3
