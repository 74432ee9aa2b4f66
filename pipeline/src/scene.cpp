// Scene files (JSON) and the flag syntax they share with the CLI. Every key is
// checked: an unknown or mistyped key is an error that names it.
#include "vl3/pipeline/scene.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <sstream>

#include "json_fields.hpp"
#include "vl3/error.hpp"
#include "vl3/image.hpp"
#include "vl3/io.hpp"

namespace vl3 {
namespace {

using nlohmann::json;
using namespace json_fields;

void readLoader(const json& node, LoadOptions& load, const std::string& source) {
  checkKeys(node, {"name", "dims", "type", "endian", "spacing", "origin", "header_bytes", "array", "component"}, source,
            "loader");
  if (node.contains("array")) load.array = text(node["array"], source, "loader.array");
  if (node.contains("component")) load.component = text(node["component"], source, "loader.component");
  if (node.contains("name")) load.loader = text(node["name"], source, "loader.name");
  if (node.contains("dims")) {
    const auto d = vec3(node["dims"], source, "loader.dims");
    load.dims = Index3(static_cast<std::int64_t>(d.x), static_cast<std::int64_t>(d.y), static_cast<std::int64_t>(d.z));
  }
  if (node.contains("type")) {
    const auto name = text(node["type"], source, "loader.type");
    load.type = parseVoxelType(name);
    if (!load.type) fail(source, "'loader.type' is '" + name + "'; expected one of " + voxelTypeNames());
  }
  if (node.contains("endian")) {
    const auto name = text(node["endian"], source, "loader.endian");
    load.endian = parseEndian(name);
    if (!load.endian) fail(source, "'loader.endian' is '" + name + "'; expected little or big");
  }
  if (node.contains("spacing")) load.spacing = vec3(node["spacing"], source, "loader.spacing");
  if (node.contains("origin")) load.origin = vec3(node["origin"], source, "loader.origin");
  if (node.contains("header_bytes")) load.headerBytes = integer(node["header_bytes"], source, "loader.header_bytes");
}

void readCamera(const json& node, CameraSpec& camera, const std::string& source) {
  checkKeys(node, {"projection", "azimuth", "elevation", "fov", "near", "eye", "target", "up", "ortho_height"}, source,
            "camera");
  if (node.contains("projection"))
    camera.projection = named(node["projection"], kProjectionNames, source, "camera.projection");
  if (node.contains("azimuth")) camera.azimuth = number(node["azimuth"], source, "camera.azimuth");
  if (node.contains("elevation")) camera.elevation = number(node["elevation"], source, "camera.elevation");
  if (node.contains("fov")) camera.fovY = number(node["fov"], source, "camera.fov");
  if (node.contains("near")) camera.nearDistance = number(node["near"], source, "camera.near");
  if (node.contains("eye")) camera.eye = vec3(node["eye"], source, "camera.eye");
  if (node.contains("target")) camera.target = vec3(node["target"], source, "camera.target");
  if (node.contains("up")) camera.up = vec3(node["up"], source, "camera.up");
  if (node.contains("ortho_height")) camera.orthoHeight = number(node["ortho_height"], source, "camera.ortho_height");
  if (!(camera.fovY > 0.0 && camera.fovY < 180.0)) fail(source, "'camera.fov' must be between 0 and 180 degrees");
}

}  // namespace

Scene sceneFromJson(const json& root, const std::string& source, const std::string& baseDir,
                    const SettingSpecs& settings) {
  std::set<std::string> keys = {"input",       "loader",     "transfer_function", "camera",
                                "size",        "step",       "early_termination", "backend",
                                "frames",      "blocks",     "background",        "out",
                                "timings",     "compositor", "radix_k",           "compress",
                                "densify",     "threads",    "interpolation",     "blend_engine",
                                "calibration", "effects"};
  for (const auto& setting : settings) keys.insert(setting.key);
  checkKeys(root, keys, source, "");
  Scene scene;
  auto resolve = [&](const std::string& path) {
    return path.rfind("synthetic:", 0) == 0 ? path : joinPath(baseDir, path);
  };
  if (root.contains("input")) scene.input = resolve(text(root["input"], source, "input"));
  if (root.contains("loader")) readLoader(root["loader"], scene.load, source);
  if (root.contains("transfer_function")) {
    const auto& tf = root["transfer_function"];
    scene.transferFunction = tf.is_string() ? TransferFunction::fromFile(resolve(tf.get<std::string>()))
                                            : TransferFunction::fromJson(tf, source + ": transfer_function");
  }
  if (root.contains("effects")) scene.effects = effectsFromJson(root["effects"], source);
  if (root.contains("camera")) readCamera(root["camera"], scene.camera, source);
  if (root.contains("size"))
    parseImageSize(text(root["size"], source, "size"), scene.width, scene.height, source + ": size");
  if (root.contains("step")) scene.step = number(root["step"], source, "step");
  if (root.contains("early_termination"))
    scene.earlyTermination = number(root["early_termination"], source, "early_termination");
  if (root.contains("backend")) scene.backend = text(root["backend"], source, "backend");
  if (root.contains("interpolation"))
    scene.interpolation =
        parseInterpolation(text(root["interpolation"], source, "interpolation"), source + ": interpolation");
  for (const auto& setting : settings)
    if (root.contains(setting.key)) scene.device.set(setting.key, text(root[setting.key], source, setting.key));
  if (root.contains("blend_engine")) scene.blendEngine = text(root["blend_engine"], source, "blend_engine");
  if (root.contains("frames")) scene.frames = integer(root["frames"], source, "frames");
  if (root.contains("blocks")) scene.blocks = integer(root["blocks"], source, "blocks");
  if (root.contains("background")) scene.background = vec3(root["background"], source, "background");
  if (root.contains("threads")) scene.threads = integer(root["threads"], source, "threads");
  if (root.contains("compositor")) scene.compositor = text(root["compositor"], source, "compositor");
  if (root.contains("calibration"))
    scene.calibration = joinPath(baseDir, text(root["calibration"], source, "calibration"));
  if (root.contains("radix_k"))
    scene.radixK = parseIntList(text(root["radix_k"], source, "radix_k"), source + ": radix_k");
  if (root.contains("densify")) scene.densify = boolean(root["densify"], source, "densify");
  if (root.contains("compress")) scene.compress = boolean(root["compress"], source, "compress");
  if (root.contains("out")) scene.out = joinPath(baseDir, text(root["out"], source, "out"));
  if (root.contains("timings")) scene.timings = joinPath(baseDir, text(root["timings"], source, "timings"));
  return scene;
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
  json j;
  j["input"] = scene.input;
  j["loader"] = {
      {"dims", scene.load.dims ? json::array({scene.load.dims->x, scene.load.dims->y, scene.load.dims->z}) : json()},
      {"type", scene.load.type ? std::string(voxelTypeName(*scene.load.type)) : ""},
      {"endian", scene.load.endian ? static_cast<int>(*scene.load.endian) : -1},
      {"spacing", scene.load.spacing
                      ? json::array({scene.load.spacing->x, scene.load.spacing->y, scene.load.spacing->z})
                      : json()},
      {"origin",
       scene.load.origin ? json::array({scene.load.origin->x, scene.load.origin->y, scene.load.origin->z}) : json()},
      {"header_bytes", scene.load.headerBytes},
      {"name", scene.load.loader},
      {"array", scene.load.array},
      {"component", scene.load.component}};
  j["transfer_function"] = scene.transferFunction ? scene.transferFunction->toJson() : json();
  const CameraSpec& c = scene.camera;
  auto optionalVec = [](const std::optional<glm::dvec3>& v) { return v ? json::array({v->x, v->y, v->z}) : json(); };
  j["camera"] = {{"projection", static_cast<int>(c.projection)},
                 {"azimuth", c.azimuth},
                 {"elevation", c.elevation},
                 {"fov", c.fovY},
                 {"near", c.nearDistance},
                 {"eye", optionalVec(c.eye)},
                 {"target", optionalVec(c.target)},
                 {"up", optionalVec(c.up)},
                 {"ortho_height", c.orthoHeight ? json(*c.orthoHeight) : json()}};
  j["size"] = {scene.width, scene.height};
  j["step"] = scene.step;
  j["early_termination"] = scene.earlyTermination;
  j["interpolation"] = interpolationName(scene.interpolation);
  j["effects"] = effectsToJson(scene.effects);
  j["backend"] = scene.backend;
  j["frames"] = scene.frames;
  j["background"] = {scene.background.x, scene.background.y, scene.background.z};
  j["compositor"] = scene.compositor;
  j["calibration"] = scene.calibration;
  j["radix_k"] = scene.radixK;
  j["compress"] = scene.compress;
  j["densify"] = scene.densify;
  j["blend_engine"] = scene.blendEngine;
  j["threads"] = scene.threads;
  j["out"] = scene.out;
  return j;
}

TransferFunction sceneTransferFunction(const Scene& scene, const ValueRange& range) {
  return scene.transferFunction ? *scene.transferFunction : TransferFunction::ramp(range.min, range.max);
}

RenderParams renderParams(const Scene& scene, const TransferFunction& tf) {
  return RenderParams{&tf, scene.step, scene.earlyTermination, scene.threads, scene.interpolation, &scene.effects};
}

Camera frameCamera(const CameraSpec& spec, const Geometry& geometry, double aspect, int frame, int frames) {
  const double turn = frames > 1 ? 360.0 * frame / frames : 0.0;
  Camera camera = orbitCamera(geometry, spec.azimuth + turn, spec.elevation, aspect, spec.projection, spec.fovY);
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
