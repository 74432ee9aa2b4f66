// What a viewer may send (docs/streaming.md), validated as a scene file is: every key checked,
// every value typed and ranged, and an error that names the key.
#pragma once
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <string_view>

#include "vl3/pipeline/scene.hpp"

namespace vl3::serve {

inline constexpr std::size_t kMaxClientMessageBytes = 64 * 1024;
// The finest step a client may ask for, in voxels: finer ones cost without showing more.
inline constexpr double kFinestLiveStep = 0.05;

// The scene keys a client may change while serving ("step", "camera.azimuth", ...): how the data
// looks, never what is read or where anything is written. Frame commands carry these too.
const std::set<std::string>& liveSceneKeys();

enum class ClientMessageType { Camera, Set, Ack, Resize };

struct ClientMessage {
  ClientMessageType type = ClientMessageType::Ack;
  std::int64_t seq = 0;
  nlohmann::json change;  // camera: {"camera": {...}}; set: the scene keys; resize: {"size": "WxH"}
};

// Parses one text message; throws vl3::Error naming what is wrong (not JSON, an unknown type
// or key, a missing or mistyped field, a message over kMaxClientMessageBytes).
ClientMessage parseClientMessage(std::string_view text);

// The largest view a client may ask for.
struct LiveLimits {
  int maxWidth = 4096;
  int maxHeight = 4096;
};

// `scene` with the message's change applied; throws vl3::Error naming the key when a value is
// out of range (the scene is not changed then). Acks change nothing.
Scene applyClientMessage(const Scene& scene, const ClientMessage& message, const LiveLimits& limits);

}  // namespace vl3::serve
