// Every compositor x 1..8 ranks (in-process threads) x several cameras equals the
// single-rank render; wrong orders are caught; compression changes bytes, not pixels.
#include <gtest/gtest.h>

#include <algorithm>

#include "compositing_fixtures.hpp"

namespace vl3 {
namespace {

using test::compositeInProcess;
using test::kCompositingSide;
using test::Outcome;
using test::Partials;
using test::renderPartials;
using test::singleRankRender;

class EveryCompositor : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryCompositor, EqualsTheSingleRankRender) {
  for (const auto& [cameraName, camera] : test::compositingCameras()) {
    const Image whole = singleRankRender(camera);
    for (int ranks = 1; ranks <= 8; ++ranks) {
      const Partials partials = renderPartials(ranks, camera);
      const Outcome outcome = compositeInProcess(GetParam(), partials);
      EXPECT_LE(test::compareImages(whole, outcome.image).maxAbsFloat, 1e-5) << cameraName << ", " << ranks << " ranks";
    }
  }
}

TEST_P(EveryCompositor, AWrongOrderIsCaught) {
  const Camera camera = orbitCamera(test::compositingVolume().geometry(), 30, 20, 1.0);
  const Image whole = singleRankRender(camera);
  Partials partials = renderPartials(4, camera);
  std::swap(partials.order[0], partials.order[1]);
  EXPECT_GT(test::compareImages(whole, compositeInProcess(GetParam(), partials).image).maxAbsFloat, 1e-3);
}

TEST_P(EveryCompositor, CompressionKeepsPixelsAndSendsFewerBytes) {
  // A sparse scene: a far camera leaves most of the image empty.
  Camera camera = orbitCamera(test::compositingVolume().geometry(), 50, 30, 1.0);
  camera.fovYDegrees = 90.0;
  const Partials partials = renderPartials(6, camera);
  const Outcome plain = compositeInProcess(GetParam(), partials);
  CompositeOptions compressed;
  compressed.compress = true;
  const Outcome packed = compositeInProcess(GetParam(), partials, compressed);
  EXPECT_EQ(test::compareImages(plain.image, packed.image).maxAbsFloat, 0.0);
  EXPECT_LT(packed.bytesSent, 0.6 * plain.bytesSent) << plain.bytesSent << " vs " << packed.bytesSent;
}

// Partial images whose every row differs (its colour holds the row, the column and the rank), so
// a share placed at the wrong rows cannot match the gathered image.
Partials markedRowPartials(int ranks) {
  Partials partials;
  const float alpha = 0.3f, side = static_cast<float>(kCompositingSide);
  for (int r = 0; r < ranks; ++r) {
    Image image(kCompositingSide, kCompositingSide);
    for (int y = 0; y < kCompositingSide; ++y)
      for (int x = 0; x < kCompositingSide; ++x)
        image.at(x, y) =
            alpha * Rgba((static_cast<float>(y) + 1) / (side + 1), (static_cast<float>(x) + 1) / (side + 1),
                         static_cast<float>(r + 1) / static_cast<float>(ranks + 1), 1.0f);
    partials.images.push_back(std::move(image));
    partials.order.push_back(ranks - 1 - r);  // front to back: the last rank nearest
  }
  return partials;
}

TEST_P(EveryCompositor, SharesCoverTheFrameOnceAndEqualTheGatheredImage) {
  for (int ranks = 1; ranks <= 8; ++ranks) {
    const Partials partials = markedRowPartials(ranks);
    const Image gathered = compositeInProcess(GetParam(), partials).image;
    const auto shares = test::sharesInProcess(GetParam(), partials);
    std::vector<int> holders(kCompositingSide, 0);
    for (const auto& share : shares) {
      ASSERT_EQ(share.width, kCompositingSide);
      ASSERT_EQ(share.pixels.size(), static_cast<std::size_t>(share.rowCount) * kCompositingSide);
      for (int y = share.firstRow; y < share.firstRow + share.rowCount; ++y) {
        ++holders[static_cast<std::size_t>(y)];
        for (int x = 0; x < kCompositingSide; ++x)
          ASSERT_EQ(share.pixels[static_cast<std::size_t>(y - share.firstRow) * kCompositingSide + x],
                    gathered.at(x, y))
              << ranks << " ranks, row " << y << ", column " << x;
      }
    }
    for (int y = 0; y < kCompositingSide; ++y)
      EXPECT_EQ(holders[static_cast<std::size_t>(y)], 1) << ranks << " ranks: row " << y << " held this many times";
  }
}

INSTANTIATE_TEST_SUITE_P(Compositors, EveryCompositor, ::testing::ValuesIn(test::compiledCompositors()),
                         [](const auto& test) {
                           std::string name = test.param;
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

}  // namespace
}  // namespace vl3
