// Display walls: layouts (grid and file) and their refusals, the swap barrier on a fake clock,
// and `vl3 serve --wall` seen by four tile clients and a controller: each tile gets only its
// pixels, the tiles swap together, and they assemble into the still with the bezels left out.
#include "vl3/serve/wall.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "test_support.hpp"
#include "vl3/error.hpp"
#include "vl3/image.hpp"
#include "vl3/serve/jpeg.hpp"
#include "websocket_client.hpp"

namespace vl3::serve {
namespace {

using nlohmann::json;
using std::chrono::milliseconds;
using std::chrono::seconds;
using vl3::test::expectErrorMentioning;
using Clock = WallBarrier::Clock;

TEST(ServeWallLayout, AGridLeavesTheBezelsOutAndSplitsThemBetweenNeighbours) {
  const WallLayout wall = gridWall(3, 2, 100, 50, 10, 6);
  EXPECT_EQ(wall.width, 3 * 100 + 2 * 10);
  EXPECT_EQ(wall.height, 2 * 50 + 6);
  ASSERT_EQ(wall.tiles.size(), 6u);
  const WallTile& middle = wall.tiles[static_cast<std::size_t>(wall.tileIndex("1,1", "tile"))];
  EXPECT_EQ(middle.rect, (PixelRect{110, 56, 210, 106}));
  EXPECT_EQ(middle.bezel, (std::array<int, 4>{5, 3, 5, 0}));
  checkWall(wall, "test");
  // At a quarter of the size the regions still cover each tile's pixels, rounded outwards.
  const auto regions = wall.regionsAt(wall.width / 4, wall.height / 4);
  EXPECT_EQ(regions[4], (PixelRect{27, 13, 53, 26}));  // 110/4, 56 x 26/106, 210/4, 106 x 26/106
  EXPECT_EQ(wall.regionsAt(wall.width, wall.height)[4], middle.rect);
}

TEST(ServeWallLayout, ALayoutFileGivesIrregularWallsAndBadOnesAreRefused) {
  const json good = json::parse(R"({"tiles": [
      {"tile": [0, 0], "x": 0, "y": 0, "width": 200, "height": 100, "bezel": [0, 0, 4, 0]},
      {"tile": [1, 0], "x": 208, "y": 20, "width": 120, "height": 80, "bezel": [4, 0, 0, 0]}]})");
  const WallLayout wall = wallFromJson(good, "wall.json");
  EXPECT_EQ(wall.width, 328);
  EXPECT_EQ(wall.height, 100);
  EXPECT_EQ(wall.tiles[1].rect, (PixelRect{208, 20, 328, 100}));
  const std::vector<std::pair<std::string, std::string>> bad = {
      {R"({"tiles": []})", "non-empty list 'tiles'"},
      {R"({"tiles": [{"tile": [0, 0], "x": 0, "y": 0, "width": 0, "height": 10}]})", "at least 1"},
      {R"({"tiles": [{"tile": [0, 0], "x": 0, "y": 0, "width": 10}]})", "no 'height'"},
      {R"({"tiles": [{"tile": [0], "x": 0, "y": 0, "width": 10, "height": 10}]})", "'tile' must be a list of 2"},
      {R"({"tiles": [{"tile": [0, 0], "x": 0, "y": 0, "width": 10, "height": 10},
                     {"tile": [1, 0], "x": 5, "y": 0, "width": 10, "height": 10}]})",
       "tiles 0,0 and 1,0 overlap"},
      {R"({"tiles": [{"tile": [0, 0], "x": 0, "y": 0, "width": 10, "height": 10, "bezel": [0, 0, 3, 0]},
                     {"tile": [1, 0], "x": 12, "y": 0, "width": 10, "height": 10}]})",
       "overlap (their pixels or bezels)"},
      {R"({"tiles": [{"tile": [0, 0], "x": 0, "y": 0, "width": 10, "height": 10},
                     {"tile": [0, 0], "x": 20, "y": 0, "width": 10, "height": 10}]})",
       "two tiles are both 0,0"},
      {R"({"tiles": [{"tile": [0, 0], "x": 0, "y": 0, "width": 40000, "height": 10}]})", "out of range"},
  };
  for (const auto& [text, words] : bad)
    expectErrorMentioning([&] { wallFromJson(json::parse(text), "wall.json"); }, {words});
  expectErrorMentioning([&] { wall.tileIndex("2,0", "tile"); }, {"the wall has no tile 2,0 (its tiles: 0,0 1,0)"});
  expectErrorMentioning([&] { wall.tileIndex("x", "tile"); }, {"not a tile address"});
  expectErrorMentioning([] { gridWall(2, 2, 0, 10, 0, 0); }, {"--tile"});
  expectErrorMentioning([] { gridWall(300, 1, 200, 10, 0, 0); }, {"past 32768 pixels"});
}

std::shared_ptr<const OutgoingFrame> frameNumbered(std::int64_t seq) {
  auto frame = std::make_shared<OutgoingFrame>();
  frame->header = {{"seq", seq}};
  return frame;
}

TEST(ServeWallBarrier, TilesSwapOnlyWhenEveryOneHasTheFrameAndTheNewestWaits) {
  WallBarrier barrier(milliseconds(500));
  const auto t = Clock::now();
  for (int tile : {1, 2, 3}) barrier.join(tile);
  auto step = barrier.offer(frameNumbered(1), t);
  ASSERT_TRUE(step.send);
  EXPECT_FALSE(step.swap);
  EXPECT_FALSE(barrier.offer(frameNumbered(2), t).send);  // waits behind frame 1
  EXPECT_FALSE(barrier.offer(frameNumbered(3), t).send);  // and replaces 2: latest frame wins
  EXPECT_FALSE(barrier.acknowledged(1, 1, t).swap);
  EXPECT_FALSE(barrier.acknowledged(2, 1, t).swap);
  step = barrier.acknowledged(3, 1, t);
  ASSERT_TRUE(step.swap);
  EXPECT_EQ(*step.swap, 1);
  ASSERT_TRUE(step.send);
  EXPECT_EQ(step.send->header["seq"], 3);
  EXPECT_EQ(barrier.inFlight(), 3);
}

TEST(ServeWallBarrier, ATileThatLeavesOrStallsIsDroppedAndOneThatCatchesUpRejoins) {
  WallBarrier barrier(milliseconds(500));
  const auto t = Clock::now();
  for (int tile : {1, 2, 3}) barrier.join(tile);
  barrier.offer(frameNumbered(1), t);
  barrier.acknowledged(1, 1, t);
  barrier.acknowledged(2, 1, t);
  auto step = barrier.leave(3, t);  // disconnected: not waited for
  ASSERT_TRUE(step.swap);
  EXPECT_EQ(*step.swap, 1);
  barrier.join(3);
  barrier.offer(frameNumbered(2), t);
  barrier.acknowledged(1, 2, t);
  barrier.acknowledged(2, 2, t);
  EXPECT_FALSE(barrier.expire(t + milliseconds(499)).swap);  // tile 3 still has time
  step = barrier.expire(t + milliseconds(500));
  ASSERT_TRUE(step.swap);
  EXPECT_EQ(*step.swap, 2);
  EXPECT_EQ(barrier.dropped(), 1);
  // Dropped, tile 3 is not waited for; its next acknowledgement brings it back.
  barrier.offer(frameNumbered(3), t + seconds(1));
  barrier.acknowledged(1, 3, t + seconds(1));
  step = barrier.acknowledged(2, 3, t + seconds(1));
  ASSERT_TRUE(step.swap);
  EXPECT_EQ(*step.swap, 3);
  barrier.acknowledged(3, 3, t + seconds(1));
  barrier.offer(frameNumbered(4), t + seconds(1));
  barrier.acknowledged(1, 4, t + seconds(1));
  EXPECT_FALSE(barrier.acknowledged(2, 4, t + seconds(1)).swap) << "tile 3 rejoined and is waited for";
  EXPECT_TRUE(barrier.acknowledged(3, 4, t + seconds(1)).swap);
}

// --- vl3 serve --wall, as tile pages and a controller meet it ---

const std::vector<std::string> kWallScene{"--input",   "synthetic:marschner-lobb:48",
                                          "--step",    "1",
                                          "--backend", "tbb",
                                          "--wall",    "2x2",
                                          "--tile",    "96x64",
                                          "--bezel",   "12,8",
                                          "--still",   "png"};

// A still (PNG) for a tile: its pieces' images at their places in the tile, as RGBA.
struct TileImage {
  std::int64_t seq = -1;
  std::vector<std::uint8_t> rgba;
  std::vector<json> headers;
};

std::vector<std::uint8_t> pngPixels(const std::vector<std::uint8_t>& png, int& width, int& height) {
  const std::string path = vl3::test::temporaryPath("wall_piece.png");
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(png.data()), static_cast<long>(png.size()));
  return readPngRgba8(path, width, height);
}

TEST(ServeWall, TilesGetTheirOwnPixelsSwapTogetherAndAssembleIntoTheStill) {
  test::ServeProcess server(kWallScene);
  const std::string token = server.token();
  std::vector<std::unique_ptr<test::WebSocketClient>> tiles;
  for (const char* address : {"0,0", "1,0", "0,1", "1,1"})
    tiles.push_back(
        std::make_unique<test::WebSocketClient>(server.port(), std::string("/ws?token=") + token + "&tile=" + address));
  test::WebSocketClient controller(server.port(), "/ws?token=" + token);
  const auto scene = controller.nextText("scene", seconds(30));
  ASSERT_TRUE(scene.has_value());
  const WallLayout wall = wallFromJson((*scene)["wall"], "scene message");
  EXPECT_EQ(wall.width, 2 * 96 + 12);
  EXPECT_EQ(wall.height, 2 * 64 + 8);
  controller.sendText(R"({"type":"camera","seq":1,"camera":{"azimuth":-40,"elevation":25}})");
  // The controller sees the whole frame: the still that reflects its camera, a PNG per tile.
  std::int64_t stillSeq = -1;
  for (int frames = 0; frames < 50 && stillSeq < 0; ++frames) {
    const auto frame = controller.nextFrame(seconds(30));
    ASSERT_TRUE(frame.has_value()) << controller.lastError() << server.errorOutput();
    if (frame->header["codec"] != "png" || frame->header["input_seq"] != 1) continue;
    stillSeq = frame->header["seq"];
    ASSERT_EQ(frame->pieces.size(), 4u);
  }
  ASSERT_GE(stillSeq, 0);
  // Every tile: frames until that still, each piece inside the tile.
  std::vector<TileImage> stills(tiles.size());
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const WallTile& tile = wall.tiles[i];
    for (int frames = 0; frames < 50 && stills[i].seq < 0; ++frames) {
      const auto frame = tiles[i]->nextFrame(seconds(30));
      ASSERT_TRUE(frame.has_value()) << tiles[i]->lastError() << server.errorOutput();
      const PixelRect region = wall.regionsAt(frame->header["frame_width"], frame->header["frame_height"])[i];
      for (const auto& piece : frame->pieces) {
        const PixelRect rect{piece.header["x"], piece.header["y"],
                             piece.header["x"].get<int>() + piece.header["width"].get<int>(),
                             piece.header["y"].get<int>() + piece.header["height"].get<int>()};
        EXPECT_EQ(piece.header["region"], static_cast<int>(i));
        EXPECT_EQ(intersect(rect, region), rect) << "a piece outside tile " << i;
      }
      ASSERT_LE(frame->header["seq"].get<std::int64_t>(), stillSeq) << "tile " << i << " missed the still";
      if (frame->header["seq"] != stillSeq) continue;
      ASSERT_EQ(frame->pieces.size(), 1u);  // one PNG a tile, joined from every rank's rows
      int w = 0, h = 0;
      stills[i] = {frame->header["seq"], pngPixels(frame->pieces[0].image, w, h), {}};
      EXPECT_EQ(w, tile.rect.width());
      EXPECT_EQ(h, tile.rect.height());
    }
    ASSERT_GE(stills[i].seq, 0) << "tile " << i << " got no still";
  }
  // The swap for that frame reaches every tile once all four have acknowledged it.
  for (auto& tile : tiles) {
    bool swapped = false;
    for (int texts = 0; texts < 100 && !swapped; ++texts) {
      const auto swap = tile->nextText("swap", seconds(10));
      ASSERT_TRUE(swap.has_value());
      swapped = (*swap)["seq"] == stillSeq;
    }
    EXPECT_TRUE(swapped);
  }
  // The tiles are the still's pixels at their places; the bezels' pixels are in none of them.
  const auto snapshot = test::httpGet(server.port(), "/snapshot.png?token=" + token);
  ASSERT_EQ(snapshot.status, 200);
  int sw = 0, sh = 0;
  const auto whole = pngPixels(std::vector<std::uint8_t>(snapshot.body.begin(), snapshot.body.end()), sw, sh);
  ASSERT_EQ(sw, wall.width);
  ASSERT_EQ(sh, wall.height);
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const PixelRect& r = wall.tiles[i].rect;
    std::vector<std::uint8_t> crop;
    for (int y = r.y0; y < r.y1; ++y) {
      const auto* row = &whole[(static_cast<std::size_t>(y) * sw + r.x0) * 4];
      crop.insert(crop.end(), row, row + static_cast<std::size_t>(r.width()) * 4);
    }
    EXPECT_EQ(stills[i].rgba, crop) << "tile " << i;
  }
}

TEST(ServeWall, BadWallsAndTileAddressesAreRefused) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--wall", "2x2"}, "--tile"},
      {{"--wall", "2x2", "--tile", "0x10"}, "--tile"},
      {{"--wall", "0x2", "--tile", "10x10"}, "--wall"},
      {{"--tile", "10x10"}, "only with --wall"},
      {{"--wall", "2x2", "--tile", "10x10", "--bezel", "3"}, "BX,BY"},
      {{"--wall", "/nonexistent/wall.json"}, "cannot open the wall layout"},
      {{"--wall", "2x1", "--tile", "10x10", "--wall-timeout", "0"}, "--wall-timeout"},
  };
  for (const auto& [flags, words] : cases) {
    std::string command = std::string(VL3_BINARY) + " serve --input synthetic:field:8 --listen 127.0.0.1:0";
    for (const auto& flag : flags) command += " '" + flag + "'";
    const auto result = vl3::test::runCommand("timeout 30 " + command);
    EXPECT_NE(result.exitCode, 0) << command;
    EXPECT_NE(result.exitCode, 124) << command << ": still running after 30 s";
    EXPECT_NE(result.err.find(words), std::string::npos) << command << "\n" << result.err;
  }
  test::ServeProcess server({"--input", "synthetic:field:16", "--wall", "2x1", "--tile", "32x32"});
  const std::string token = server.token();
  const auto page = test::httpGet(server.port(), "/wall?token=" + token + "&tile=1,0");
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("wall.js"), std::string::npos);
  const auto outOfRange = test::httpGet(server.port(), "/wall?token=" + token + "&tile=5,0");
  EXPECT_EQ(outOfRange.status, 400);
  EXPECT_NE(outOfRange.body.find("the wall has no tile 5,0 (its tiles: 0,0 1,0)"), std::string::npos)
      << outOfRange.body;
  EXPECT_EQ(test::httpGet(server.port(), "/wall?token=" + token).status, 400);
  EXPECT_EQ(test::httpGet(server.port(), "/wall?tile=0,0").status, 401);
  EXPECT_EQ(test::upgradeStatus(server.port(), "/ws?token=" + token + "&tile=0,7"), 400);
  // A wall larger than --max-size still takes camera messages: the scene's own size is allowed.
  test::ServeProcess wide({"--input", "synthetic:field:16", "--wall", "2x1", "--tile", "64x64", "--max-size", "64x64"});
  test::WebSocketClient controller(wide.port(), "/ws?token=" + wide.token());
  controller.sendText(R"({"type":"camera","seq":3,"camera":{"azimuth":10}})");
  bool reflected = false;
  for (int frames = 0; frames < 20 && !reflected; ++frames) {
    std::vector<std::string> texts;
    const auto frame = controller.nextFrame(seconds(30), &texts);
    ASSERT_TRUE(frame.has_value()) << wide.errorOutput();
    for (const auto& text : texts) EXPECT_EQ(text.find("\"error\""), std::string::npos) << text;
    reflected = frame->header["input_seq"] == 3;
  }
  EXPECT_TRUE(reflected);
  test::ServeProcess plain({"--input", "synthetic:field:16"});
  EXPECT_EQ(test::httpGet(plain.port(), "/wall?token=" + plain.token() + "&tile=0,0").status, 404);
  EXPECT_EQ(test::upgradeStatus(plain.port(), "/ws?token=" + plain.token() + "&tile=0,0"), 400);
}

}  // namespace
}  // namespace vl3::serve
