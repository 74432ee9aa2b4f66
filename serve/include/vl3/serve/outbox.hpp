// What waits to go to one client: a bounded queue of text messages and one frame, the latest
// (latest frame wins), which goes out once fewer than kFramesInFlight frames are unacknowledged.
#pragma once
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "vl3/image_pieces.hpp"

namespace vl3::serve {

// A client's last message that a frame reflects, and how long it waited for the frame in
// progress when it arrived before this frame's render could start.
struct ReflectedInput {
  std::int64_t seq = -1;
  double waitedSeconds = 0;
};

// A frame as the render loop hands it to every client: the header's common fields and the
// encoded pieces, each sent as a message of its own with its place (x, y, width, height) and
// its number among the client's (piece, pieces); each client's copy adds its own `input_seq`,
// `input_wait_s` and `send_s`, and a wall's tile gets only its region's pieces.
struct OutgoingFrame {
  nlohmann::json header;  // with "seq"
  std::vector<EncodedPiece> pieces;
  std::map<int, ReflectedInput> inputs;                                            // by client id
  std::chrono::steady_clock::time_point ready = std::chrono::steady_clock::now();  // encoded, offered
};

inline constexpr int kFramesInFlight = 2;
inline constexpr std::size_t kMaxQueuedTexts = 64;

class Outbox {
 public:
  // A text waits behind the others; when kMaxQueuedTexts wait already it is dropped.
  void pushText(std::string text);
  // Replaces the frame waiting, if any (that one is dropped).
  void offerFrame(std::shared_ptr<const OutgoingFrame> frame);
  // The client has every frame up to `seq`.
  void acknowledge(std::int64_t seq);

  struct Item {
    std::string text;                            // a text message, or
    std::shared_ptr<const OutgoingFrame> frame;  // a frame (counted in flight from now)
  };
  // The next message that may go now: texts first, then the waiting frame while fewer than
  // kFramesInFlight sent frames are unacknowledged.
  std::optional<Item> next();
  void clear();

  long framesDropped() const { return framesDropped_; }
  long textsDropped() const { return textsDropped_; }
  std::size_t inFlight() const { return unacknowledged_.size(); }

 private:
  std::deque<std::string> texts_;
  std::shared_ptr<const OutgoingFrame> frame_;
  std::deque<std::int64_t> unacknowledged_;
  long framesDropped_ = 0, textsDropped_ = 0;
};

}  // namespace vl3::serve
