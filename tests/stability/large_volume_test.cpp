// Stability case 8 (scale): a volume of more than 2^31 voxels, on every compiled backend (an
// instance each): a small bright cube stored beyond index 2^31 renders like it in a small volume.
#include <gtest/gtest.h>

#include "test_support.hpp"

namespace vl3 {
namespace {

constexpr std::int64_t kCubeLo = 1280, kCubeHi = 1290;

// 1300^3 = 2.197e9 voxels > 2^31, with the cube at [1280, 1290)^3; made once for every
// backend's instance (2.2 GB).
const Volume& bigVolume() {
  static const Volume big = [] {
    const std::int64_t n = 1300;
    Volume volume(Geometry{{n, n, n}, {1, 1, 1}, {0, 0, 0}}, VoxelType::UInt8);
    for (std::int64_t z = kCubeLo; z < kCubeHi; ++z)
      for (std::int64_t y = kCubeLo; y < kCubeHi; ++y)
        for (std::int64_t x = kCubeLo; x < kCubeHi; ++x) volume.setValue(x, y, z, 200);
    return volume;
  }();
  return big;
}

class LargeVolume : public ::testing::TestWithParam<std::string> {};

TEST_P(LargeVolume, IndexesBeyondTwoToTheThirtyOne) {
  const std::string backend = GetParam();
  if (!test::requireBackend(backend)) GTEST_SKIP() << backend << " unavailable";
  const Volume& big = bigVolume();
  ASSERT_GT(big.linearIndex(kCubeLo, kCubeLo, kCubeLo), std::int64_t{1} << 31);
  const std::int64_t m = 30, offset = kCubeLo - 10;
  Volume small(Geometry{{m, m, m}, {1, 1, 1}, glm::dvec3(static_cast<double>(offset))}, VoxelType::UInt8);
  for (std::int64_t z = 10; z < 20; ++z)
    for (std::int64_t y = 10; y < 20; ++y)
      for (std::int64_t x = 10; x < 20; ++x) small.setValue(x, y, z, 200);

  Camera camera;
  camera.projection = Projection::Orthographic;
  camera.target = glm::dvec3(1284.7, 1284.3, 1284.9);
  camera.eye = camera.target - glm::dvec3(2000.0, 0.0, 0.0);
  camera.orthoHeight = 24.0;
  const TransferFunction tf({{0, {1, 1, 1}}, {200, {1, 0.5, 0.2}}}, {{0, 0.0}, {200, 0.5}}, std::nullopt);
  const Image fromBig = test::renderVolume(backend, big, camera, tf, 24, 24, 0.5);
  const Image fromSmall = test::renderVolume(backend, small, camera, tf, 24, 24, 0.5);
  EXPECT_GT(fromBig.at(12, 12).a, 0.5f) << backend << ": the cube must be visible";
  EXPECT_LT(fromBig.at(0, 0).a, 1e-6f) << backend;
  // float backends hold positions near 1285 to about 1e-4 voxel, so allow that;
  // a wrong index would misplace or lose the cube altogether.
  const double tolerance = backend == "reference" ? 1e-6 : 1e-3;
  EXPECT_LE(test::compareImages(fromBig, fromSmall).maxAbsFloat, tolerance) << backend;
}

INSTANTIATE_TEST_SUITE_P(AllBackends, LargeVolume, ::testing::ValuesIn(test::compiledBackends()),
                         [](const auto& test) { return test.param; });

}  // namespace
}  // namespace vl3
