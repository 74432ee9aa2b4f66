// The viewer's messages: parsed, checked against the scene table's own codecs, applied.
#include "vl3/serve/client_message.hpp"

#include <cmath>
#include <set>
#include <string>

#include "vl3/error.hpp"
#include "vl3/pipeline/frame_loop.hpp"
#include "vl3/pipeline/scene_settings.hpp"

namespace vl3::serve {

const std::set<std::string>& liveSceneKeys() {
  static const std::set<std::string> keys = [] {
    std::set<std::string> k{"size",       "step",         "transfer_function", "effects", "early_termination",
                            "background", "interpolation"};
    for (const auto& setting : sceneSettings())
      if (setting.group() == "camera") k.insert(setting.key);
    return k;
  }();
  return keys;
}

namespace {

using nlohmann::json;

const std::string kSource = "message";

const std::set<std::string>& cameraKeys() {
  static const std::set<std::string> keys = [] {
    std::set<std::string> k;
    for (const auto& setting : sceneSettings())
      if (setting.group() == "camera") k.insert(setting.key);
    return k;
  }();
  return keys;
}

void requireOnly(const json& root, const std::set<std::string>& keys) {
  for (const auto& [key, value] : root.items())
    if (!keys.count(key)) {
      std::string list;
      for (const auto& name : keys) list += (list.empty() ? "" : ", ") + name;
      fail(kSource, "unknown key '" + key + "' (expected one of: " + list + ")");
    }
}

std::int64_t sequenceNumber(const json& root) {
  if (!root.contains("seq")) fail(kSource, "'seq' is missing");
  const json& seq = root["seq"];
  if (!seq.is_number_integer() || seq.get<std::int64_t>() < 0) fail(kSource, "'seq' must be an integer of 0 or more");
  return seq.get<std::int64_t>();
}

const json& objectField(const json& root, const char* key) {
  if (!root.contains(key)) fail(kSource, std::string("'") + key + "' is missing");
  if (!root[key].is_object()) fail(kSource, std::string("'") + key + "' must be an object");
  return root[key];
}

int dimension(const json& root, const char* key) {
  if (!root.contains(key)) fail(kSource, std::string("'") + key + "' is missing");
  const json& value = root[key];
  if (!value.is_number_integer() || value.get<std::int64_t>() < 1 || value.get<std::int64_t>() > kMaxImageSide)
    fail(kSource, std::string("'") + key + "' must be an integer from 1 to " + std::to_string(kMaxImageSide));
  return static_cast<int>(value.get<std::int64_t>());
}

}  // namespace

ClientMessage parseClientMessage(std::string_view text) {
  if (text.size() > kMaxClientMessageBytes)
    fail(kSource,
         std::to_string(text.size()) + " bytes is over the limit of " + std::to_string(kMaxClientMessageBytes));
  const json root = json::parse(text, nullptr, false);
  if (root.is_discarded()) fail(kSource, "not valid JSON (or not UTF-8)");
  if (!root.is_object()) fail(kSource, "must be a JSON object");
  if (!root.contains("type") || !root["type"].is_string()) fail(kSource, "'type' is missing or not a string");
  const std::string type = root["type"].get<std::string>();
  ClientMessage message;
  if (type == "camera") {
    requireOnly(root, {"type", "seq", "camera"});
    message.type = ClientMessageType::Camera;
    message.seq = sequenceNumber(root);
    message.change = json{{"camera", objectField(root, "camera")}};
  } else if (type == "set") {
    requireOnly(root, {"type", "seq", "scene"});
    message.type = ClientMessageType::Set;
    message.seq = sequenceNumber(root);
    message.change = objectField(root, "scene");
  } else if (type == "ack") {
    requireOnly(root, {"type", "seq"});
    message.type = ClientMessageType::Ack;
    message.seq = sequenceNumber(root);
  } else if (type == "resize") {
    requireOnly(root, {"type", "width", "height"});
    message.type = ClientMessageType::Resize;
    message.change =
        json{{"size", std::to_string(dimension(root, "width")) + "x" + std::to_string(dimension(root, "height"))}};
  } else {
    fail(kSource, "unknown type '" + type + "' (expected one of: ack, camera, resize, set)");
  }
  return message;
}

Scene applyClientMessage(const Scene& scene, const ClientMessage& message, const LiveLimits& limits) {
  if (message.type == ClientMessageType::Ack) return scene;
  const json& change = message.change;
  if (change.contains("transfer_function") && change["transfer_function"].is_string())
    fail(kSource, "transfer_function: a server takes the function itself, not a file's path");
  Scene changed = scene;
  applySceneChange(changed, change, kSource,
                   message.type == ClientMessageType::Camera ? cameraKeys() : liveSceneKeys());
  if (changed.width > limits.maxWidth || changed.height > limits.maxHeight)
    fail(kSource, "size: " + std::to_string(changed.width) + "x" + std::to_string(changed.height) +
                      " is over this server's limit of " + std::to_string(limits.maxWidth) + "x" +
                      std::to_string(limits.maxHeight) + " (--max-size)");
  if (!(changed.step >= kFinestLiveStep))
    fail(kSource, "step: " + std::to_string(changed.step) + " is out of range (a server renders steps of at least " +
                      std::to_string(kFinestLiveStep) + " voxels)");
  if (!(changed.earlyTermination > 0.0 && changed.earlyTermination <= 1.0))
    fail(kSource, "early_termination: must be above 0 and at most 1");
  try {
    validateScene(changed);
  } catch (const Error& e) {
    fail(kSource, e.what());
  }
  return changed;
}

}  // namespace vl3::serve
