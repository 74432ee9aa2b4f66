// Scene files (JSON), read and written through the table of scene settings. Every key is
// checked: an unknown or mistyped key is an error that names it.
#include "vl3/pipeline/scene.hpp"

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>

#include "json_fields.hpp"
#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/pipeline/scene_settings.hpp"

namespace vl3 {

using json_fields::checkKeys;
using json_fields::text;
using nlohmann::json;

namespace {

// Reads into `scene` the keys of `root` that `rows` declare; a key neither they nor `extraKeys`
// name fails, named with the keys it could have been.
void readSettings(Scene& scene, const json& root, const SceneFile& file, const std::vector<const SceneSetting*>& rows,
                  const std::set<std::string>& extraKeys) {
  std::set<std::string> keys = extraKeys;
  std::map<std::string, std::set<std::string>> groups;  // "camera" -> its keys
  for (const SceneSetting* setting : rows) {
    keys.insert(setting->group().empty() ? setting->key : setting->group());
    if (!setting->group().empty()) groups[setting->group()].insert(setting->name());
  }
  checkKeys(root, keys, file.source, "");
  for (const auto& [group, names] : groups)
    if (root.contains(group)) checkKeys(root.at(group), names, file.source, group);
  for (const SceneSetting* setting : rows) {
    const json* holder = &root;
    if (!setting->group().empty()) holder = root.contains(setting->group()) ? &root.at(setting->group()) : nullptr;
    if (holder && holder->contains(setting->name())) setting->read(scene, holder->at(setting->name()), file);
  }
}

}  // namespace

Scene sceneFromJson(const json& root, const std::string& source, const std::string& baseDir,
                    const SettingSpecs& settings) {
  std::vector<const SceneSetting*> rows;
  for (const auto& setting : sceneSettings()) rows.push_back(&setting);
  std::set<std::string> componentKeys;
  for (const auto& setting : settings) componentKeys.insert(setting.key);
  Scene scene;
  readSettings(scene, root, SceneFile{source, baseDir}, rows, componentKeys);
  for (const auto& setting : settings)
    if (root.contains(setting.key)) scene.device.set(setting.key, text(root[setting.key], source, setting.key));
  return scene;
}

void applySceneChange(Scene& scene, const json& change, const std::string& source,
                      const std::set<std::string>& allowed) {
  std::vector<const SceneSetting*> rows;
  for (const auto& setting : sceneSettings())
    if (allowed.count(setting.key)) rows.push_back(&setting);
  Scene changed = scene;
  readSettings(changed, change, SceneFile{source, ""}, rows, {});
  scene = std::move(changed);
}

Scene readSceneFile(const std::string& path, const SettingSpecs& settings) {
  json root;
  try {
    root = json::parse(readTextFile(path));
  } catch (const json::parse_error& e) {
    fail(path, std::string("not valid JSON: ") + e.what());
  }
  return sceneFromJson(root, path, directoryOf(path), settings);
}

json sceneToJson(const Scene& scene) {
  json j = json::object();
  for (const auto& setting : sceneSettings()) {
    json value = setting.write(scene);
    if (value.is_null()) continue;
    (setting.group().empty() ? j : j[setting.group()])[setting.name()] = std::move(value);
  }
  return j;
}

TransferFunction sceneTransferFunction(const Scene& scene, const ValueRange& range) {
  return scene.transferFunction ? *scene.transferFunction : TransferFunction::ramp(range.min, range.max);
}

RenderParams renderParams(const Scene& scene, const TransferFunction& tf) {
  return RenderParams{&tf, scene.step, scene.earlyTermination, scene.threads, scene.interpolation, &scene.effects};
}

namespace {

// The thinnest axis of the volume's box (z, then y, on ties): a one-slice volume's normal.
int thinnestAxis(const Geometry& geometry) {
  const glm::dvec3 extent = geometry.worldMax() - geometry.worldMin();
  int axis = 2;
  for (int a = 1; a >= 0; --a)
    if (extent[a] < extent[axis]) axis = a;
  return axis;
}

// A slab: an axis of two points while the others have more, which is how vl3 reads a one-slice
// volume (a DICOM slice, a 2D image); seen with the default orbit it is looked at face on.
bool looksStraightAtSlice(const CameraSpec& spec, const Geometry& geometry) {
  if (spec.slice) return *spec.slice;
  const CameraSpec defaults;
  if (spec.eye || spec.azimuth != defaults.azimuth || spec.elevation != defaults.elevation) return false;
  const Index3& d = geometry.dims;
  for (int a = 0; a < 3; ++a)
    if (d[a] == 2 && d[(a + 1) % 3] > 2 && d[(a + 2) % 3] > 2) return true;
  return false;
}

// Looking down the thinnest axis from its positive side at the orbit's distance, with y up
// for a z slice and z up otherwise; an orbit's turn spins the view about that axis.
void lookStraightAtSlice(Camera& camera, const Geometry& geometry, double turnDegrees) {
  const int axis = thinnestAxis(geometry);
  glm::dvec3 normal(0.0), up(0.0);
  normal[axis] = 1.0;
  up[axis == 2 ? 1 : 2] = 1.0;
  const double distance = glm::length(camera.eye - camera.target);
  const double angle = turnDegrees * std::numbers::pi / 180.0;
  camera.eye = camera.target + normal * distance;
  camera.up = up * std::cos(angle) + glm::cross(normal, up) * std::sin(angle);
}

}  // namespace

Camera frameCamera(const CameraSpec& spec, const Geometry& geometry, double aspect, int frame, int frames) {
  const double turn = frames > 1 ? 360.0 * frame / frames : 0.0;
  Camera camera = orbitCamera(geometry, spec.azimuth + turn, spec.elevation, aspect, spec.projection, spec.fovY);
  if (looksStraightAtSlice(spec, geometry)) lookStraightAtSlice(camera, geometry, turn);
  if (spec.target) camera.target = *spec.target;
  if (spec.up) camera.up = *spec.up;
  if (spec.eye) {
    // An explicit eye orbits its target about the up axis.
    const glm::dvec3 axis = glm::normalize(camera.up);
    const glm::dvec3 offset = *spec.eye - camera.target;
    const double angle = turn * std::numbers::pi / 180.0;
    const glm::dvec3 rotated = offset * std::cos(angle) + glm::cross(axis, offset) * std::sin(angle) +
                               axis * glm::dot(axis, offset) * (1.0 - std::cos(angle));
    camera.eye = camera.target + rotated;
  }
  if (spec.orthoHeight) camera.orthoHeight = *spec.orthoHeight;
  camera.nearDistance = spec.nearDistance;
  return camera;
}

}  // namespace vl3
