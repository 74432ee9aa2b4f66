// libFuzzer target over what a `vl3 serve` client may send: every input is parsed as a client
// message and, when it parses, applied to a scene; anything but a vl3::Error is a finding.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "vl3/error.hpp"
#include "vl3/serve/client_message.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const vl3::Scene scene = [] {
    vl3::Scene s;
    s.input = "synthetic:marschner-lobb:32";
    return s;
  }();
  try {
    const auto message = vl3::serve::parseClientMessage(std::string_view(reinterpret_cast<const char*>(data), size));
    (void)vl3::serve::applyClientMessage(scene, message, vl3::serve::LiveLimits{});
  } catch (const vl3::Error&) {
  }
  return 0;
}
