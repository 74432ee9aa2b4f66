// The frame message's framing: length prefix, JSON header, image bytes.
#include "vl3/serve/wire.hpp"

#include <cstring>

#include "vl3/error.hpp"

namespace vl3::serve {

std::vector<std::uint8_t> framePrefix(const nlohmann::json& header) {
  const std::string text = header.dump();
  const auto length = static_cast<std::uint32_t>(text.size());
  std::vector<std::uint8_t> prefix(4 + text.size());
  for (int i = 0; i < 4; ++i) prefix[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(length >> (8 * i));
  std::memcpy(prefix.data() + 4, text.data(), text.size());
  return prefix;
}

FrameMessage parseFrameMessage(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < 4) fail("frame message", "shorter than its 4-byte length");
  const std::uint32_t length =
      bytes[0] | (bytes[1] << 8) | (bytes[2] << 16) | (static_cast<std::uint32_t>(bytes[3]) << 24);
  if (length > bytes.size() - 4) fail("frame message", "its header's length runs past the message");
  FrameMessage message;
  try {
    message.header = nlohmann::json::parse(bytes.begin() + 4, bytes.begin() + 4 + length);
  } catch (const nlohmann::json::exception& e) {
    fail("frame message", std::string("header is not valid JSON: ") + e.what());
  }
  message.image.assign(bytes.begin() + 4 + length, bytes.end());
  return message;
}

std::string errorMessage(const std::string& message) {
  return nlohmann::json{{"type", "error"}, {"message", message}}.dump(-1, ' ', false,
                                                                      nlohmann::json::error_handler_t::replace);
}

}  // namespace vl3::serve
