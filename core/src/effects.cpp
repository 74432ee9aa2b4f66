// The scene's effects: parsing, the variant they select, and the tables and per-frame
// constants every backend builds them from.
#include "vl3/effects.hpp"

#include <deque>
#include <iomanip>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "json_fields.hpp"
#include "vl3/error.hpp"

namespace vl3 {
namespace {

using nlohmann::json;
using namespace json_fields;

double nonNegative(const json& value, const std::string& source, const std::string& key) {
  const double v = number(value, source, key);
  if (v < 0.0) fail(source, "'" + key + "' must not be negative");
  return v;
}

void readShading(const json& node, Shading& shading, const std::string& source) {
  if (node.is_boolean()) {
    shading.enabled = node.get<bool>();
    return;
  }
  checkKeys(node, {"ambient", "diffuse", "specular", "shininess", "gradient_threshold", "lights"}, source,
            "effects.shading");
  shading.enabled = true;
  const std::string at = "effects.shading.";
  if (node.contains("ambient")) shading.ambient = nonNegative(node["ambient"], source, at + "ambient");
  if (node.contains("diffuse")) shading.diffuse = nonNegative(node["diffuse"], source, at + "diffuse");
  if (node.contains("specular")) shading.specular = nonNegative(node["specular"], source, at + "specular");
  if (node.contains("shininess")) shading.shininess = nonNegative(node["shininess"], source, at + "shininess");
  if (node.contains("gradient_threshold"))
    shading.gradientThreshold = nonNegative(node["gradient_threshold"], source, at + "gradient_threshold");
  if (!node.contains("lights")) return;
  if (!node["lights"].is_array()) fail(source, "'" + at + "lights' must be an array of lights");
  for (const auto& item : node["lights"]) {
    checkKeys(item, {"direction", "headlight", "intensity"}, source, at + "lights[]");
    Light light;
    const bool head = item.contains("headlight") && boolean(item["headlight"], source, at + "lights[].headlight");
    if (item.contains("direction") == head)
      fail(source, "each of '" + at + "lights' needs a 'direction' or \"headlight\": true (not both)");
    if (!head) {
      light.direction = vec3(item["direction"], source, at + "lights[].direction");
      if (glm::length(light.direction) == 0.0) fail(source, "a light's 'direction' must not be zero");
    }
    if (item.contains("intensity")) light.intensity = nonNegative(item["intensity"], source, at + "lights[].intensity");
    shading.lights.push_back(light);
  }
}

void readClipPlanes(const json& node, std::vector<ClipPlane>& planes, const std::string& source) {
  if (!node.is_array()) fail(source, "'effects.clip_planes' must be an array of {\"point\", \"normal\"}");
  for (const auto& item : node) {
    checkKeys(item, {"point", "normal"}, source, "effects.clip_planes[]");
    if (!item.contains("normal")) fail(source, "each of 'effects.clip_planes' needs a 'normal'");
    ClipPlane plane;
    plane.normal = vec3(item["normal"], source, "effects.clip_planes[].normal");
    if (glm::length(plane.normal) == 0.0) fail(source, "a clip plane's 'normal' must not be zero");
    if (item.contains("point")) plane.point = vec3(item["point"], source, "effects.clip_planes[].point");
    planes.push_back(plane);
  }
}

constexpr NamedValue<RayMode> kRayModeNames[] = {{RayMode::EmissionAbsorption, "emission-absorption"},
                                                 {RayMode::MaximumIntensity, "mip"},
                                                 {RayMode::Isosurface, "isosurface"}};

}  // namespace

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

Effects effectsFromJson(const json& node, const std::string& source) {
  checkKeys(node, {"mode", "iso_value", "shading", "clip_planes", "jitter", "pre_integrated"}, source, "effects");
  Effects effects;
  if (node.contains("mode")) effects.mode = named(node["mode"], kRayModeNames, source, "effects.mode");
  if (node.contains("iso_value")) effects.isoValue = number(node["iso_value"], source, "effects.iso_value");
  if (effects.mode == RayMode::Isosurface && !node.contains("iso_value"))
    fail(source, "'effects.mode' isosurface needs 'effects.iso_value'");
  if (node.contains("shading")) readShading(node["shading"], effects.shading, source);
  if (node.contains("clip_planes")) readClipPlanes(node["clip_planes"], effects.clipPlanes, source);
  if (node.contains("jitter")) {
    const json& jitter = node["jitter"];
    if (jitter.is_boolean()) {
      if (jitter.get<bool>()) effects.jitterSeed = 1u;
    } else if (jitter.is_number_integer() && jitter.get<std::int64_t>() >= 0 &&
               jitter.get<std::int64_t>() <= 0xffffffffLL) {
      effects.jitterSeed = static_cast<std::uint32_t>(jitter.get<std::int64_t>());
    } else {
      fail(source, "'effects.jitter' must be true, false or a seed (an integer from 0 to 4294967295)");
    }
  }
  if (node.contains("pre_integrated"))
    effects.preIntegrated = boolean(node["pre_integrated"], source, "effects.pre_integrated");
  if (effects.preIntegrated && effects.mode != RayMode::EmissionAbsorption)
    fail(source, "'effects.pre_integrated' applies to emission-absorption only, not to " +
                     std::string(rayModeName(effects.mode)));
  return effects;
}

json effectsToJson(const Effects& effects) {
  json lights = json::array();
  for (const Light& light : effects.shading.lights)
    lights.push_back(
        {{"direction", {light.direction.x, light.direction.y, light.direction.z}}, {"intensity", light.intensity}});
  json planes = json::array();
  for (const ClipPlane& plane : effects.clipPlanes)
    planes.push_back({{"point", {plane.point.x, plane.point.y, plane.point.z}},
                      {"normal", {plane.normal.x, plane.normal.y, plane.normal.z}}});
  const Shading& s = effects.shading;
  return {{"mode", rayModeName(effects.mode)},
          {"iso_value", effects.isoValue},
          {"shading",
           {{"enabled", s.enabled},
            {"ambient", s.ambient},
            {"diffuse", s.diffuse},
            {"specular", s.specular},
            {"shininess", s.shininess},
            {"gradient_threshold", s.gradientThreshold},
            {"lights", lights}}},
          {"clip_planes", planes},
          {"jitter", effects.jitterSeed ? json(*effects.jitterSeed) : json(false)},
          {"pre_integrated", effects.preIntegrated}};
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
  return table;
}

std::shared_ptr<const PreIntegratedTable> cachedPreIntegratedTable(const TransferFunction& tf, double dt,
                                                                   double unitDistance) {
  struct Entry {
    std::string key;
    std::shared_ptr<const PreIntegratedTable> table;
  };
  static std::mutex mutex;
  static std::deque<Entry> recent;  // the last few tables (blocks and frames of one scene share one)
  std::ostringstream key;
  key << std::setprecision(17) << dt << " " << unitDistance << " " << tf.toJson().dump();
  std::lock_guard<std::mutex> lock(mutex);
  for (const Entry& entry : recent)
    if (entry.key == key.str()) return entry.table;
  auto table = std::make_shared<const PreIntegratedTable>(buildPreIntegratedTable(tf, dt / 2.0, unitDistance));
  recent.push_front({key.str(), table});
  if (recent.size() > 4) recent.pop_back();
  return table;
}

SampleTable sampleTableFor(const TransferFunction& tf, double dt, double unitDistance, const Effects* effects) {
  // One unit distance's alpha is the transfer function's opacity itself.
  if (effects && effects->mode == RayMode::MaximumIntensity) return buildSampleTable(tf, unitDistance, unitDistance);
  return buildSampleTable(tf, dt, unitDistance);
}

std::vector<std::pair<std::string, int>> effectDefines(const Effects* effects) {
  const Effects none;
  const Effects& e = effects ? *effects : none;
  const int mode = e.mode == RayMode::MaximumIntensity ? 1 : e.mode == RayMode::Isosurface ? 2 : 0;
  return {{"VL3_EFFECTS", effects && effects->any() ? 1 : 0},
          {"VL3_MODE", mode},
          {"VL3_SHADE", e.shading.enabled ? 1 : 0},
          {"VL3_CLIP", e.clipPlanes.empty() ? 0 : 1},
          {"VL3_JITTER", e.jitterSeed ? 1 : 0},
          {"VL3_PREINT", e.preIntegrated ? 1 : 0}};
}

DeviceEffects deviceEffects(const Effects& effects, const Geometry& global, const TransferFunction& tf,
                            const PreIntegratedTable* table, const std::string& backend) {
  const EffectFrame frame = effectFrame(effects, global);
  if (frame.planes.size() > kDeviceMaxPlanes || frame.lights.size() > kDeviceMaxLights)
    fail(backend, "the kernels take at most " + std::to_string(kDeviceMaxPlanes) + " clip planes and " +
                      std::to_string(kDeviceMaxLights) + " lights; the scene has " +
                      std::to_string(frame.planes.size()) + " and " + std::to_string(frame.lights.size()));
  DeviceEffects fx{};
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
                                    double dt, double unitDistance, const std::string& backend) {
  DeviceEffectsData data;
  if (!effects || !effects->any()) return data;
  if (effects->preIntegrated) data.table = cachedPreIntegratedTable(tf, dt, unitDistance);
  data.constants = deviceEffects(*effects, global, tf, data.table.get(), backend);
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
