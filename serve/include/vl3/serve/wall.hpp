// Display walls (docs/streaming.md): one frame cut into tiles, each shown by a page of its own,
// the bezels' pixels left out so that lines continue across the physical frames; and the
// barrier that makes every tile swap to frame k together.
#pragma once
#include <array>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "vl3/image.hpp"
#include "vl3/serve/outbox.hpp"

namespace vl3::serve {

struct WallTile {
  int column = 0, row = 0;     // its address, /wall?tile=C,R
  PixelRect rect;              // the pixels it shows, in the wall's frame
  std::array<int, 4> bezel{};  // the frame around it in pixels: left, top, right, bottom
};

struct WallLayout {
  int width = 0, height = 0;  // the frame: every tile with its bezel inside it
  std::vector<WallTile> tiles;

  // The index of tile "C,R" (as /wall?tile= gives it); throws vl3::Error naming `where`.
  int tileIndex(const std::string& address, const std::string& where) const;
  // Each tile's rect in a frame rendered at width x height (interactive frames are smaller).
  std::vector<PixelRect> regionsAt(int frameWidth, int frameHeight) const;
  nlohmann::json toJson() const;
};

// --wall COLSxROWS --tile WxH [--bezel BX,BY]: a regular wall, BX and BY the gap between
// neighbouring tiles' pixels (both bezels together).
WallLayout gridWall(int columns, int rows, int tileWidth, int tileHeight, int bezelX, int bezelY);
// A wall from a layout file: {"tiles": [{"tile": [C, R], "x": X, "y": Y, "width": W,
// "height": H, "bezel": [L, T, R, B]}, ...]}; the frame is the tiles' bounding box.
WallLayout wallFromJson(const nlohmann::json& json, const std::string& source);
WallLayout readWallLayout(const std::string& path);
// Refuses zero or absurd sizes, repeated addresses and tiles whose bezels overlap, naming them.
void checkWall(const WallLayout& wall, const std::string& where);

// Tiles swap together: a frame goes to every connected tile, and frame k is shown (a "swap"
// message to every tile) once each tile waited for has acknowledged it, as SAGE2 does. A tile
// that has not acknowledged within the timeout is dropped from the barrier (it rejoins with its
// next acknowledgement); one that disconnects leaves it at once. The newest frame waits while
// one is in flight (latest frame wins). Not thread-safe: the caller's lock guards it.
class WallBarrier {
 public:
  using Clock = std::chrono::steady_clock;
  // What the caller does next: tell every tile to show `swap`, then send `send` to every tile.
  struct Step {
    std::optional<std::int64_t> swap;
    std::shared_ptr<const OutgoingFrame> send;
  };

  explicit WallBarrier(Clock::duration timeout) : timeout_(timeout) {}
  void join(int client);
  Step leave(int client, Clock::time_point now);
  Step offer(std::shared_ptr<const OutgoingFrame> frame, Clock::time_point now);
  Step acknowledged(int client, std::int64_t seq, Clock::time_point now);
  Step expire(Clock::time_point now);

  std::optional<std::int64_t> inFlight() const { return inFlight_; }
  // When the frame in flight times out (none in flight: nullopt).
  std::optional<Clock::time_point> deadline() const;
  long dropped() const { return dropped_; }
  std::int64_t swaps() const { return swaps_; }

 private:
  void begin(const std::shared_ptr<const OutgoingFrame>& frame, Clock::time_point now);
  Step completeIfDone(Clock::time_point now);

  Clock::duration timeout_;
  std::set<int> connected_, members_, waiting_;  // members: those the barrier waits for
  std::optional<std::int64_t> inFlight_;
  Clock::time_point sentAt_{};
  std::shared_ptr<const OutgoingFrame> pending_;
  long dropped_ = 0;
  std::int64_t swaps_ = 0;
};

}  // namespace vl3::serve
