// The scene file's "effects" object: read with every key checked (an unknown or mistyped
// key is an error naming it), and written back in the same syntax.
#include <nlohmann/json.hpp>

#include "json_fields.hpp"
#include "vl3/error.hpp"
#include "vl3/pipeline/scene.hpp"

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
  checkKeys(node, {"ambient", "diffuse", "specular", "shininess", "gradient", "gradient_threshold", "lights"}, source,
            "effects.shading");
  shading.enabled = true;
  const std::string at = "effects.shading.";
  if (node.contains("ambient")) shading.ambient = nonNegative(node["ambient"], source, at + "ambient");
  if (node.contains("diffuse")) shading.diffuse = nonNegative(node["diffuse"], source, at + "diffuse");
  if (node.contains("specular")) shading.specular = nonNegative(node["specular"], source, at + "specular");
  if (node.contains("shininess")) shading.shininess = nonNegative(node["shininess"], source, at + "shininess");
  if (node.contains("gradient"))
    shading.gradient = named(node["gradient"], kGradientMethodNames, source, at + "gradient");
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

}  // namespace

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
  for (const Light& light : effects.shading.lights) {
    const glm::dvec3& d = light.direction;
    json item = {{"intensity", light.intensity}};
    if (glm::length(d) == 0.0)
      item["headlight"] = true;
    else
      item["direction"] = {d.x, d.y, d.z};
    lights.push_back(item);
  }
  json planes = json::array();
  for (const ClipPlane& plane : effects.clipPlanes)
    planes.push_back({{"point", {plane.point.x, plane.point.y, plane.point.z}},
                      {"normal", {plane.normal.x, plane.normal.y, plane.normal.z}}});
  const Shading& s = effects.shading;
  const json shading = !s.enabled ? json(false)
                                  : json{{"ambient", s.ambient},
                                         {"diffuse", s.diffuse},
                                         {"specular", s.specular},
                                         {"shininess", s.shininess},
                                         {"gradient", gradientMethodName(s.gradient)},
                                         {"gradient_threshold", s.gradientThreshold},
                                         {"lights", lights}};
  return {{"mode", rayModeName(effects.mode)},
          {"iso_value", effects.isoValue},
          {"shading", shading},
          {"clip_planes", planes},
          {"jitter", effects.jitterSeed ? json(*effects.jitterSeed) : json(false)},
          {"pre_integrated", effects.preIntegrated}};
}

}  // namespace vl3
