// The server's binary frame message (docs/streaming.md): a 4-byte little-endian length, a UTF-8
// JSON header of that length, then the encoded image.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

namespace vl3::serve {

// The length prefix and the header's bytes, which go out before the image's.
std::vector<std::uint8_t> framePrefix(const nlohmann::json& header);

// A whole frame message, as a client reads it; throws vl3::Error naming what is malformed.
struct FrameMessage {
  nlohmann::json header;
  std::vector<std::uint8_t> image;
};
FrameMessage parseFrameMessage(std::span<const std::uint8_t> bytes);

// A text message the server sends: {"type":"error","message":...}.
std::string errorMessage(const std::string& message);

}  // namespace vl3::serve
