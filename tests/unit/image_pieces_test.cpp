// PNGs from pieces: rows compressed apart and joined decode to exactly the frame's bytes, for any
// split, order and region; gaps, overlaps and foreign pieces are refused; pieces survive packing.
#include "vl3/image_pieces.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <random>

#include "test_support.hpp"
#include "vl3/error.hpp"

namespace vl3 {
namespace {

// A frame with smooth areas, edges, noise and flat background, as 8-bit RGBA.
std::vector<std::uint8_t> testFrame(int width, int height) {
  std::vector<std::uint8_t> rgba(static_cast<std::size_t>(width) * height * 4);
  std::mt19937 random(7);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      auto* p = &rgba[(static_cast<std::size_t>(y) * width + x) * 4];
      const bool inside = (x - width / 2) * (x - width / 2) + (y - height / 2) * (y - height / 2) < width * height / 6;
      p[0] = static_cast<std::uint8_t>(inside ? x * 255 / width : 0);
      p[1] = static_cast<std::uint8_t>(inside ? y * 255 / height : 0);
      p[2] = static_cast<std::uint8_t>(x > width * 3 / 4 ? random() % 256 : 40);
      p[3] = 255;
    }
  return rgba;
}

std::vector<std::uint8_t> decoded(const std::vector<std::uint8_t>& png, int& width, int& height) {
  const std::string path = test::temporaryPath("pieces.png");
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(png.data()), static_cast<long>(png.size()));
  return readPngRgba8(path, width, height);
}

// The rows of `region` as pieces cut at `cuts` (row numbers inside it).
std::vector<EncodedPiece> piecesOf(const std::vector<std::uint8_t>& frame, int frameWidth, const PixelRect& region,
                                   std::vector<int> cuts) {
  cuts.insert(cuts.begin(), region.y0);
  cuts.push_back(region.y1);
  std::vector<EncodedPiece> pieces;
  const std::size_t stride = static_cast<std::size_t>(frameWidth) * 4;
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    const PixelRect rows{region.x0, cuts[i], region.x1, cuts[i + 1]};
    pieces.push_back(encodePngRows(&frame[cuts[i] * stride + static_cast<std::size_t>(region.x0) * 4], stride, rows));
  }
  return pieces;
}

std::vector<std::uint8_t> crop(const std::vector<std::uint8_t>& frame, int frameWidth, const PixelRect& r) {
  std::vector<std::uint8_t> out;
  for (int y = r.y0; y < r.y1; ++y) {
    const auto* row = &frame[(static_cast<std::size_t>(y) * frameWidth + r.x0) * 4];
    out.insert(out.end(), row, row + static_cast<std::size_t>(r.width()) * 4);
  }
  return out;
}

TEST(ImagePieces, AnySplitOfTheRowsAssemblesToTheFramesPixels) {
  const int width = 173, height = 97;
  const auto frame = testFrame(width, height);
  const PixelRect whole{0, 0, width, height};
  std::mt19937 random(3);
  const std::vector<std::vector<int>> splits = {{}, {1}, {48}, {1, 2, 3}, {10, 11, 60, 96}, {13, 26, 39, 52, 65, 78}};
  for (const auto& cuts : splits) {
    auto pieces = piecesOf(frame, width, whole, cuts);
    std::shuffle(pieces.begin(), pieces.end(), random);  // rank 0 may receive them in any order
    int w = 0, h = 0;
    const auto pixels = decoded(assemblePng(whole, std::move(pieces)), w, h);
    ASSERT_EQ(w, width);
    ASSERT_EQ(h, height);
    EXPECT_EQ(pixels, frame) << cuts.size() + 1 << " pieces";
  }
}

TEST(ImagePieces, ARegionAssemblesToItsCrop) {
  const int width = 120, height = 80;
  const auto frame = testFrame(width, height);
  const PixelRect tile{37, 21, 101, 70};
  int w = 0, h = 0;
  const auto pixels = decoded(assemblePng(tile, piecesOf(frame, width, tile, {30, 31, 55})), w, h);
  EXPECT_EQ(w, tile.width());
  EXPECT_EQ(h, tile.height());
  EXPECT_EQ(pixels, crop(frame, width, tile));
}

TEST(ImagePieces, AWholeImageEncodesAsOnePieceOfTheSameBytes) {
  Image image(31, 17);
  for (int y = 0; y < 17; ++y)
    for (int x = 0; x < 31; ++x) image.at(x, y) = Rgba(0.5f * x / 31.0f, 0.5f * y / 17.0f, 0.1f, 0.5f);
  const glm::vec3 background(0.0f, 0.0f, 1.0f);
  const auto rgba = toRgba8(image, background);
  const PixelRect whole{0, 0, 31, 17};
  EXPECT_EQ(encodePng(image, background), assemblePng(whole, {encodePngRows(rgba.data(), 31 * 4, whole)}));
}

// Noise does not compress: 2048x2600 pixels of it make more than 16 MiB of deflate, which goes
// out as several IDAT chunks.
TEST(ImagePieces, AFileOfSeveralDataChunksDecodes) {
  const int width = 2048, height = 2600;
  std::vector<std::uint8_t> frame(static_cast<std::size_t>(width) * height * 4);
  std::mt19937 random(11);
  for (std::size_t i = 0; i < frame.size(); ++i) frame[i] = i % 4 == 3 ? 255 : static_cast<std::uint8_t>(random());
  const PixelRect whole{0, 0, width, height};
  const auto png = assemblePng(whole, piecesOf(frame, width, whole, {900, 1800}));
  ASSERT_GT(png.size(), std::size_t{16} << 20);
  int w = 0, h = 0;
  EXPECT_EQ(decoded(png, w, h), frame);
}

TEST(ImagePieces, GapsOverlapsAndForeignPiecesAreRefused) {
  const int width = 40, height = 30;
  const auto frame = testFrame(width, height);
  const PixelRect whole{0, 0, width, height};
  auto pieces = piecesOf(frame, width, whole, {10, 20});
  auto expectRefusal = [&](std::vector<EncodedPiece> some, const std::string& words) {
    try {
      assemblePng(whole, std::move(some));
      ADD_FAILURE() << "accepted; expected: " << words;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  expectRefusal({pieces[0], pieces[2]}, "row 10 is in no piece");
  expectRefusal({pieces[0], pieces[1]}, "row 20 is in no piece");
  expectRefusal({pieces[0], pieces[0], pieces[1], pieces[2]}, "row 0 is in two pieces");
  auto narrow = piecesOf(frame, width, {0, 0, 20, height}, {});
  expectRefusal(narrow, "not whole rows of its region");
  auto jpeg = pieces;
  jpeg[1].codec = kCodecJpeg;
  expectRefusal(jpeg, "a piece is jpeg");
}

TEST(ImagePieces, PiecesSurvivePackingAndATruncatedMessageIsRefused) {
  const int width = 50, height = 20;
  const auto frame = testFrame(width, height);
  auto pieces = piecesOf(frame, width, {5, 0, 45, height}, {7});
  pieces[1].region = 3;
  const Message packed = packPieces(pieces);
  const auto back = unpackPieces(packed);
  ASSERT_EQ(back.size(), pieces.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].rect, pieces[i].rect);
    EXPECT_EQ(back[i].region, pieces[i].region);
    EXPECT_EQ(back[i].codec, pieces[i].codec);
    EXPECT_EQ(back[i].adler, pieces[i].adler);
    EXPECT_EQ(back[i].rawBytes, pieces[i].rawBytes);
    EXPECT_EQ(back[i].bytes, pieces[i].bytes);
  }
  EXPECT_TRUE(unpackPieces(packPieces({})).empty());
  Message cut(packed.begin(), packed.end() - 3);
  EXPECT_THROW(unpackPieces(cut), Error);
  Message extra = packed;
  extra.push_back(std::byte{0});
  EXPECT_THROW(unpackPieces(extra), Error);
}

}  // namespace
}  // namespace vl3
