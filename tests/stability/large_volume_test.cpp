// Stability case 8 (scale): a volume of more than 2^31 voxels, on every backend: a small
// bright cube stored beyond index 2^31 renders like the same cube in a small volume.
#include <gtest/gtest.h>

#include "test_support.hpp"

namespace vl3 {
namespace {

TEST(LargeVolume, IndexesBeyondTwoToTheThirtyOne) {
  const std::int64_t n = 1300;  // 1300^3 = 2.197e9 voxels > 2^31
  Volume big(Geometry{{n, n, n}, {1, 1, 1}, {0, 0, 0}}, VoxelType::UInt8);
  const std::int64_t lo = 1280, hi = 1290;
  ASSERT_GT(big.linearIndex(lo, lo, lo), std::int64_t{1} << 31);
  for (std::int64_t z = lo; z < hi; ++z)
    for (std::int64_t y = lo; y < hi; ++y)
      for (std::int64_t x = lo; x < hi; ++x) big.setValue(x, y, z, 200);

  const std::int64_t m = 30, offset = lo - 10;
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
  for (const std::string& backend : test::availableBackends()) {
    const Image fromBig = test::renderVolume(backend, big, camera, tf, 24, 24, 0.5);
    const Image fromSmall = test::renderVolume(backend, small, camera, tf, 24, 24, 0.5);
    EXPECT_GT(fromBig.at(12, 12).a, 0.5f) << backend << ": the cube must be visible";
    EXPECT_LT(fromBig.at(0, 0).a, 1e-6f) << backend;
    // float backends hold positions near 1285 to about 1e-4 voxel, so allow that;
    // a wrong index would misplace or lose the cube altogether.
    const double tolerance = backend == "reference" ? 1e-6 : 1e-3;
    EXPECT_LE(test::compareImages(fromBig, fromSmall).maxAbsFloat, tolerance) << backend;
  }
}

}  // namespace
}  // namespace vl3
