// Decomposition invariance: the volume split into 1, 2, 3, 7 and 8 blocks, each
// rendered on its own and blended in visibility order, equals the unsplit render.
#include <gtest/gtest.h>

#include "test_support.hpp"
#include "vl3/loaders/synthetic.hpp"

namespace vl3 {
namespace {

class DecompositionInvariance : public ::testing::TestWithParam<std::string> {};

TEST_P(DecompositionInvariance, SplitRendersEqualTheWhole) {
  const std::string backend = GetParam();
  Volume volume = makeSyntheticVolume("marschner-lobb", {37, 31, 29}, VoxelType::Float32);
  volume.geometry().spacing = {1.0, 1.2, 0.9};
  const TransferFunction tf({{0.0, {0.1, 0.2, 0.9}}, {1.0, {0.9, 0.3, 0.1}}}, {{0.0, 0.0}, {1.0, 0.6}}, std::nullopt);
  for (const auto& [cameraName, camera] : test::standardCameras(volume.geometry())) {
    // Early termination is per block, so it is switched off for an exact comparison.
    const Image whole = test::renderVolume(backend, volume, camera, tf, 64, 64, 0.7, 1, 1.0);
    ASSERT_TRUE(test::showsSomething(whole, 50)) << cameraName;
    for (int blocks : {2, 3, 7, 8}) {
      const Image split = test::renderVolume(backend, volume, camera, tf, 64, 64, 0.7, blocks, 1.0);
      EXPECT_LE(test::compareImages(whole, split).maxAbsFloat, 1e-5) << cameraName << ", " << blocks << " blocks";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, DecompositionInvariance, ::testing::ValuesIn(test::availableBackends()),
                         [](const auto& test) { return test.param; });

}  // namespace
}  // namespace vl3
