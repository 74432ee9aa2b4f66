// Documented policy: a NaN or infinite voxel makes every sample that interpolates
// from it transparent; the rest of the image is unaffected, on every backend and path.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "test_support.hpp"

namespace vl3 {
namespace {

class NonFinite : public ::testing::TestWithParam<std::string> {};

TEST_P(NonFinite, BadVoxelsAreTransparentAndLocal) {
  const std::string tested = GetParam();
  if (!test::requireBackend(tested)) GTEST_SKIP() << tested << " unavailable";
  Volume clean(Geometry{{24, 24, 24}, {1, 1, 1}, {0, 0, 0}}, VoxelType::Float32);
  for (std::int64_t z = 0; z < 24; ++z)
    for (std::int64_t y = 0; y < 24; ++y)
      for (std::int64_t x = 0; x < 24; ++x) clean.setValue(x, y, z, 0.5 + 0.4 * std::sin(0.3 * x + 0.2 * y));
  Volume dirty(clean.geometry(), VoxelType::Float32);
  std::copy(clean.bytes(), clean.bytes() + clean.byteSize(), dirty.mutableBytes());
  // A column of bad voxels along z at (x, y) = (5, 5): NaN, +Inf and -Inf.
  for (std::int64_t z = 0; z < 24; ++z)
    dirty.setValue(5, 5, z,
                   z % 3 == 0   ? std::numeric_limits<double>::quiet_NaN()
                   : z % 3 == 1 ? std::numeric_limits<double>::infinity()
                                : -std::numeric_limits<double>::infinity());
  const TransferFunction tf({{0.0, {1, 1, 1}}, {1.0, {1, 0, 0}}}, {{0.0, 0.2}, {1.0, 0.4}}, std::nullopt);
  Camera top;
  top.projection = Projection::Orthographic;
  top.eye = {11.5, 11.5, 100.0};
  top.target = {11.5, 11.5, 0.0};
  top.up = {0, 1, 0};
  top.orthoHeight = 24.0;
  std::vector<std::pair<std::string, Interpolation>> runs = {{tested, Interpolation::Exact}};
  if (builtinRegistries().backends.create(tested, "backend")->capabilities().filteredInterpolation)
    runs.emplace_back(tested, Interpolation::Filtered);
  for (const auto& [name, interpolation] : runs) {
    const std::string backend = name + (interpolation == Interpolation::Filtered ? " (filtered)" : "");
    const Image good = test::renderVolume(name, clean, top, tf, 24, 24, 1.0, 1, 0.999, interpolation);
    const Image bad = test::renderVolume(name, dirty, top, tf, 24, 24, 1.0, 1, 0.999, interpolation);
    int finite = 0, far = 0;
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 24; ++x) {
        const Rgba p = bad.at(x, y);
        finite += std::isfinite(p.r) && std::isfinite(p.a);
        // Pixel (x, y) looks down world (x, 23 - y); rays more than one voxel from the
        // column read no bad voxel.
        const double wx = x, wy = 23.0 - y;
        if (std::abs(wx - 5.0) > 1.0 || std::abs(wy - 5.0) > 1.0) {
          ++far;
          for (int c = 0; c < 4; ++c) EXPECT_FLOAT_EQ(p[c], good.at(x, y)[c]) << backend << " " << x << "," << y;
        }
      }
    EXPECT_EQ(finite, 24 * 24) << backend;
    EXPECT_GT(far, 500);
    // The ray through the column itself samples only bad interpolations: transparent.
    const int px = 5, py = 23 - 5;
    EXPECT_EQ(bad.at(px, py).a, 0.0f) << backend;
    EXPECT_GT(good.at(px, py).a, 0.5f) << backend;
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, NonFinite, ::testing::ValuesIn(test::compiledBackends()),
                         [](const auto& test) { return test.param; });

}  // namespace
}  // namespace vl3
