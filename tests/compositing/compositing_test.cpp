// Every compositor x 1..8 ranks (in-process threads) x several cameras equals the
// single-rank render; wrong orders are caught; compression changes bytes, not pixels.
#include <gtest/gtest.h>

#include <algorithm>

#include "compositing_fixtures.hpp"

namespace vl3 {
namespace {

using test::compositeInProcess;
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

INSTANTIATE_TEST_SUITE_P(Compositors, EveryCompositor, ::testing::ValuesIn(test::compiledCompositors()),
                         [](const auto& test) {
                           std::string name = test.param;
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

}  // namespace
}  // namespace vl3
