// Wall layouts (a grid or a file) with their checks, and the swap barrier.
#include "vl3/serve/wall.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "vl3/error.hpp"
#include "vl3/parse.hpp"

namespace vl3::serve {

namespace {

std::string addressOf(const WallTile& tile) { return std::to_string(tile.column) + "," + std::to_string(tile.row); }

// The tile with its bezel: what may not overlap another's.
PixelRect outerRect(const WallTile& tile) {
  return {tile.rect.x0 - tile.bezel[0], tile.rect.y0 - tile.bezel[1], tile.rect.x1 + tile.bezel[2],
          tile.rect.y1 + tile.bezel[3]};
}

int integerField(const nlohmann::json& tile, const char* key, const std::string& where) {
  if (!tile.contains(key)) fail(where, std::string("has no '") + key + "'");
  const auto& value = tile[key];
  if (!value.is_number_integer()) fail(where, std::string("'") + key + "' must be an integer");
  const auto v = value.get<std::int64_t>();
  if (std::abs(v) > kMaxImageSide) fail(where, std::string("'") + key + "' is out of range");
  return static_cast<int>(v);
}

std::vector<int> integerList(const nlohmann::json& value, std::size_t count, const std::string& what,
                             const std::string& where) {
  if (!value.is_array() || value.size() != count)
    fail(where, "'" + what + "' must be a list of " + std::to_string(count) + " integers");
  std::vector<int> out;
  for (const auto& item : value) {
    if (!item.is_number_integer() || std::abs(item.get<std::int64_t>()) > kMaxImageSide)
      fail(where, "'" + what + "' must be a list of " + std::to_string(count) + " integers");
    out.push_back(item.get<int>());
  }
  return out;
}

}  // namespace

int WallLayout::tileIndex(const std::string& address, const std::string& where) const {
  const auto comma = address.find(',');
  int column = -1, row = -1;
  try {
    if (comma == std::string::npos) throw Error("");
    column = static_cast<int>(parseInteger(address.substr(0, comma), where));
    row = static_cast<int>(parseInteger(address.substr(comma + 1), where));
  } catch (const Error&) {
    fail(where, "'" + address + "' is not a tile address C,R (column, row from 0)");
  }
  for (std::size_t i = 0; i < tiles.size(); ++i)
    if (tiles[i].column == column && tiles[i].row == row) return static_cast<int>(i);
  std::string known;
  for (const auto& tile : tiles) {
    if (!known.empty()) known += ' ';  // apart: GCC 12 warns wrongly of overlap in "" + string
    known += addressOf(tile);
  }
  fail(where, "the wall has no tile " + address + " (its tiles: " + known + ")");
}

std::vector<PixelRect> WallLayout::regionsAt(int frameWidth, int frameHeight) const {
  const double sx = static_cast<double>(frameWidth) / width, sy = static_cast<double>(frameHeight) / height;
  std::vector<PixelRect> regions;
  for (const auto& tile : tiles) {
    // Rounded outwards, so that a smaller frame still covers every tile's pixels.
    const PixelRect r{static_cast<int>(std::floor(tile.rect.x0 * sx)), static_cast<int>(std::floor(tile.rect.y0 * sy)),
                      static_cast<int>(std::ceil(tile.rect.x1 * sx)), static_cast<int>(std::ceil(tile.rect.y1 * sy))};
    regions.push_back(intersect(r, {0, 0, frameWidth, frameHeight}));
  }
  return regions;
}

nlohmann::json WallLayout::toJson() const {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& tile : tiles)
    list.push_back({{"tile", {tile.column, tile.row}},
                    {"x", tile.rect.x0},
                    {"y", tile.rect.y0},
                    {"width", tile.rect.width()},
                    {"height", tile.rect.height()},
                    {"bezel", tile.bezel}});
  return {{"width", width}, {"height", height}, {"tiles", list}};
}

WallLayout gridWall(int columns, int rows, int tileWidth, int tileHeight, int bezelX, int bezelY) {
  if (columns < 1 || rows < 1) fail("--wall", "a wall needs at least one column and one row");
  if (tileWidth < 1 || tileHeight < 1) fail("--tile", "a tile needs a size of at least 1x1");
  if (bezelX < 0 || bezelY < 0) fail("--bezel", "bezels cannot be negative");
  const auto side = [](std::int64_t n, std::int64_t size, std::int64_t gap) { return n * size + (n - 1) * gap; };
  if (side(columns, tileWidth, bezelX) > kMaxImageSide || side(rows, tileHeight, bezelY) > kMaxImageSide)
    fail("--wall", "the wall's frame would be " + std::to_string(side(columns, tileWidth, bezelX)) + "x" +
                       std::to_string(side(rows, tileHeight, bezelY)) + ", past " + std::to_string(kMaxImageSide) +
                       " pixels a side");
  WallLayout wall;
  wall.width = static_cast<int>(side(columns, tileWidth, bezelX));
  wall.height = static_cast<int>(side(rows, tileHeight, bezelY));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < columns; ++c) {
      const int x = c * (tileWidth + bezelX), y = r * (tileHeight + bezelY);
      // Each neighbour's half of the gap is its bezel; the wall's outer edge has none.
      const std::array<int, 4> bezel{c > 0 ? bezelX / 2 : 0, r > 0 ? bezelY / 2 : 0,
                                     c + 1 < columns ? bezelX - bezelX / 2 : 0, r + 1 < rows ? bezelY - bezelY / 2 : 0};
      wall.tiles.push_back({c, r, {x, y, x + tileWidth, y + tileHeight}, bezel});
    }
  return wall;
}

WallLayout wallFromJson(const nlohmann::json& json, const std::string& source) {
  if (!json.is_object() || !json.contains("tiles") || !json["tiles"].is_array() || json["tiles"].empty())
    fail(source, "a wall layout is an object with a non-empty list 'tiles'");
  WallLayout wall;
  int x1 = 0, y1 = 0;
  for (std::size_t i = 0; i < json["tiles"].size(); ++i) {
    const auto& item = json["tiles"][i];
    const std::string where = source + ": tiles[" + std::to_string(i) + "]";
    if (!item.is_object()) fail(where, "must be an object");
    if (!item.contains("tile")) fail(where, "has no 'tile' (its address [C, R])");
    const auto address = integerList(item["tile"], 2, "tile", where);
    WallTile tile;
    tile.column = address[0];
    tile.row = address[1];
    if (tile.column < 0 || tile.row < 0) fail(where, "'tile' must be [C, R] from 0");
    const int x = integerField(item, "x", where), y = integerField(item, "y", where);
    const int w = integerField(item, "width", where), h = integerField(item, "height", where);
    if (x < 0 || y < 0) fail(where, "'x' and 'y' cannot be negative");
    if (w < 1 || h < 1) fail(where, "a tile needs a width and height of at least 1");
    tile.rect = {x, y, x + w, y + h};
    if (item.contains("bezel")) {
      const auto b = integerList(item["bezel"], 4, "bezel", where);
      if (std::any_of(b.begin(), b.end(), [](int v) { return v < 0; })) fail(where, "bezels cannot be negative");
      tile.bezel = {b[0], b[1], b[2], b[3]};
    }
    x1 = std::max(x1, tile.rect.x1);
    y1 = std::max(y1, tile.rect.y1);
    wall.tiles.push_back(tile);
  }
  wall.width = x1;
  wall.height = y1;
  checkWall(wall, source);
  return wall;
}

WallLayout readWallLayout(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, "cannot open the wall layout");
  try {
    return wallFromJson(nlohmann::json::parse(in), path);
  } catch (const nlohmann::json::exception& e) {
    fail(path, std::string("the wall layout is not valid JSON: ") + e.what());
  }
}

void checkWall(const WallLayout& wall, const std::string& where) {
  if (wall.width < 1 || wall.height < 1 || wall.width > kMaxImageSide || wall.height > kMaxImageSide)
    fail(where, "the wall's frame is " + std::to_string(wall.width) + "x" + std::to_string(wall.height) +
                    "; each side must be 1 to " + std::to_string(kMaxImageSide));
  for (std::size_t i = 0; i < wall.tiles.size(); ++i)
    for (std::size_t j = i + 1; j < wall.tiles.size(); ++j) {
      const auto &a = wall.tiles[i], &b = wall.tiles[j];
      if (a.column == b.column && a.row == b.row) fail(where, "two tiles are both " + addressOf(a));
      if (!intersect(outerRect(a), outerRect(b)).empty())
        fail(where, "tiles " + addressOf(a) + " and " + addressOf(b) + " overlap (their pixels or bezels)");
    }
}

void WallBarrier::join(int client) {
  connected_.insert(client);
  members_.insert(client);
}

WallBarrier::Step WallBarrier::leave(int client, Clock::time_point now) {
  connected_.erase(client);
  members_.erase(client);
  waiting_.erase(client);
  return completeIfDone(now);
}

WallBarrier::Step WallBarrier::offer(std::shared_ptr<const OutgoingFrame> frame, Clock::time_point now) {
  if (inFlight_) {
    pending_ = std::move(frame);
    return {};
  }
  begin(frame, now);
  return {std::nullopt, std::move(frame)};
}

WallBarrier::Step WallBarrier::acknowledged(int client, std::int64_t seq, Clock::time_point now) {
  if (!connected_.count(client)) return {};
  members_.insert(client);  // a dropped tile that keeps up rejoins
  if (inFlight_ && seq >= *inFlight_) waiting_.erase(client);
  return completeIfDone(now);
}

WallBarrier::Step WallBarrier::expire(Clock::time_point now) {
  if (inFlight_ && now - sentAt_ >= timeout_) {
    for (int client : waiting_) members_.erase(client);
    dropped_ += static_cast<long>(waiting_.size());
    waiting_.clear();
  }
  return completeIfDone(now);
}

std::optional<WallBarrier::Clock::time_point> WallBarrier::deadline() const {
  if (!inFlight_) return std::nullopt;
  return sentAt_ + timeout_;
}

void WallBarrier::begin(const std::shared_ptr<const OutgoingFrame>& frame, Clock::time_point now) {
  inFlight_ = frame->header.at("seq").get<std::int64_t>();
  waiting_ = members_;
  sentAt_ = now;
}

WallBarrier::Step WallBarrier::completeIfDone(Clock::time_point now) {
  Step step;
  if (!inFlight_ || !waiting_.empty()) return step;
  step.swap = *inFlight_;
  ++swaps_;
  inFlight_.reset();
  if (pending_) {
    // Sent with the swap; if no tile waits for it, the next expire swaps it.
    begin(pending_, now);
    step.send = std::move(pending_);
  }
  return step;
}

}  // namespace vl3::serve
