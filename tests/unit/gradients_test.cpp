// The three gradient rules against closed forms (a linear field, a quadratic's known
// differences), the precomputed volume's quantisation, boxes and budget, and auto's choice.
#include "vl3/render/gradients.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"
#include "vl3/error.hpp"
#include "vl3/render/effects.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {
namespace {

Volume fieldOf(const Index3& dims, double (*f)(double, double, double)) {
  Volume volume(Geometry{dims, {1, 1, 1}, {0, 0, 0}}, VoxelType::Float32);
  for (std::int64_t z = 0; z < dims.z; ++z)
    for (std::int64_t y = 0; y < dims.y; ++y)
      for (std::int64_t x = 0; x < dims.x; ++x)
        volume.setValue(x, y, z, f(static_cast<double>(x), static_cast<double>(y), static_cast<double>(z)));
  return volume;
}

double linear(double x, double y, double z) { return 3.0 * x - 2.0 * y + 0.5 * z + 7.0; }
double quadratic(double x, double, double) { return x * x; }

const glm::dvec3 kLo(0.0), kHi(9.0, 7.0, 6.0);
const glm::dvec3 kInterior[] = {{3.25, 2.5, 1.75}, {4.0, 3.0, 2.0}, {1.9, 5.1, 4.6}, {7.99, 1.01, 3.5}};

TEST(Gradients, EveryRuleGivesALinearFieldsSlope) {
  const Volume volume = fieldOf({10, 8, 7}, linear);
  const auto valueAt = [&](const glm::dvec3& p) { return test::trilinearAt(volume, p); };
  const GradientVolume stored = buildGradientVolume(volume, Index3(0), volume.geometry());
  const auto storedAt = [&](const glm::dvec3& c) {
    const Index3 i(c);
    return stored.at<double>(i.x, i.y, i.z);
  };
  for (const glm::dvec3& p : kInterior) {
    const glm::dvec3 central = centralGradient<double>(valueAt, p, kLo, kHi);
    const glm::dvec3 trilinear = trilinearGradient<double>(valueAt, p, kLo, kHi);
    const glm::dvec3 precomputed = interpolatedGradient<double>(storedAt, p, kLo, kHi);
    for (int a = 0; a < 3; ++a) {
      const double slope = glm::dvec3(3.0, -2.0, 0.5)[a];
      EXPECT_NEAR(central[a], slope, 1e-12) << a;
      EXPECT_NEAR(trilinear[a], slope, 1e-12) << a;
      // 16 bits over the largest component (3): within half a step of 3 / 32767.
      EXPECT_NEAR(precomputed[a], slope, 0.5 * 3.0 / 32767 + 1e-12) << a;
    }
  }
}

// f = x^2: central differences at a voxel are 2x exactly, so the precomputed gradient blends
// 2x linearly (2 p.x between voxels); the cell's own derivative is (c+1)^2 - c^2 = 2c + 1
// across cell [c, c + 1]; central differences of the interpolant at p are 2 p.x only where
// both taps' cells blend the same way (at voxels).
TEST(Gradients, AQuadraticsKnownDifferences) {
  const Volume volume = fieldOf({12, 3, 3}, quadratic);
  const glm::dvec3 hi(11.0, 2.0, 2.0);
  const auto valueAt = [&](const glm::dvec3& p) { return test::trilinearAt(volume, p); };
  const GradientVolume stored = buildGradientVolume(volume, Index3(0), volume.geometry());
  const auto storedAt = [&](const glm::dvec3& c) {
    const Index3 i(c);
    return stored.at<double>(i.x, i.y, i.z);
  };
  const double quantum = stored.scale;
  EXPECT_NEAR(quantum, 21.0 / 32767, 1e-15);  // the largest difference: (121 - 100) / 1 at the face
  for (const double x : {2.0, 3.5, 5.25, 8.75}) {
    const glm::dvec3 p(x, 1.0, 1.0);
    EXPECT_NEAR(interpolatedGradient<double>(storedAt, p, kLo, hi).x, 2.0 * x, quantum) << x;
    EXPECT_NEAR(trilinearGradient<double>(valueAt, p, kLo, hi).x, 2.0 * std::floor(x) + 1.0, 1e-12) << x;
    EXPECT_DOUBLE_EQ(trilinearGradient<double>(valueAt, p, kLo, hi).y, 0.0);
  }
  EXPECT_NEAR(centralGradient<double>(valueAt, glm::dvec3(4.0, 1.0, 1.0), kLo, hi).x, 8.0, 1e-12);
  // The faces are one-sided: (f(1) - f(0)) / 1 at x = 0 and (f(11) - f(10)) / 1 at x = 11.
  EXPECT_NEAR(stored.at<double>(0, 1, 1).x, 1.0, quantum);
  EXPECT_NEAR(stored.at<double>(11, 1, 1).x, 21.0, quantum);
  // p on the last face stays in the last cell.
  EXPECT_NEAR(trilinearGradient<double>(valueAt, glm::dvec3(11.0, 1.0, 1.0), kLo, hi).x, 21.0, 1e-12);
}

// Away from the faces the central difference of the interpolant at p is the trilinear blend of
// the voxels' central differences (the taps' cells are p's cell shifted by one voxel), so the
// precomputed gradient of any field is the central one to its 16-bit rounding.
TEST(Gradients, PrecomputedIsCentralToItsRoundingAwayFromTheFaces) {
  Volume volume(Geometry{{10, 8, 7}, {1, 1, 1}, {0, 0, 0}}, VoxelType::Float32);
  std::uint32_t state = 12345;
  auto next = [&] { return (state = state * 1664525u + 1013904223u) >> 8; };
  for (std::int64_t i = 0; i < volume.voxelCount(); ++i)
    volume.setValue(i % 10, (i / 10) % 8, i / 80, static_cast<double>(next() % 1000) / 7.0);
  const auto valueAt = [&](const glm::dvec3& p) { return test::trilinearAt(volume, p); };
  const GradientVolume stored = buildGradientVolume(volume, Index3(0), volume.geometry());
  const auto storedAt = [&](const glm::dvec3& c) {
    const Index3 i(c);
    return stored.at<double>(i.x, i.y, i.z);
  };
  for (int k = 0; k < 200; ++k) {
    const glm::dvec3 p(1.0 + 7.0 * (next() % 1000) / 1000.0, 1.0 + 5.0 * (next() % 1000) / 1000.0,
                       1.0 + 4.0 * (next() % 1000) / 1000.0);
    const glm::dvec3 difference =
        interpolatedGradient<double>(storedAt, p, kLo, kHi) - centralGradient<double>(valueAt, p, kLo, kHi);
    EXPECT_LE(glm::length(difference), std::sqrt(3.0) * 0.5 * stored.scale + 1e-9) << k;
  }
}

TEST(Gradients, NonFiniteNeighboursGiveNoGradient) {
  Volume volume = fieldOf({6, 6, 6}, linear);
  volume.setValue(3, 3, 3, std::nan(""));
  const auto valueAt = [&](const glm::dvec3& p) { return volume.value(Index3(p).x, Index3(p).y, Index3(p).z); };
  EXPECT_EQ(trilinearGradient<double>(valueAt, glm::dvec3(2.5, 2.5, 2.5), kLo, glm::dvec3(5.0)), glm::dvec3(0.0));
  const GradientVolume stored = buildGradientVolume(volume, Index3(0), volume.geometry());
  EXPECT_EQ(stored.at<double>(2, 3, 3), glm::dvec3(0.0));        // its +x tap is the NaN
  EXPECT_NEAR(stored.at<double>(3, 3, 3).x, 3.0, stored.scale);  // its own taps are finite
  EXPECT_NE(stored.at<double>(1, 1, 1), glm::dvec3(0.0));
}

// A block's gradients clamp their taps to the volume, not to the block: a block starting inside
// the volume has two-sided differences at its first voxel, as the whole volume's.
TEST(Gradients, ABlocksGradientsAndBoxesAreTheWholeVolumes) {
  const Volume volume = fieldOf({10, 8, 7}, quadratic);
  const GradientVolume whole = buildGradientVolume(volume, Index3(0), volume.geometry());
  const Index3 lo(4, 2, 1), dims(5, 4, 4);
  Volume part(Geometry{dims, {1, 1, 1}, {0, 0, 0}}, VoxelType::Float32);
  for (std::int64_t z = 0; z < dims.z; ++z)
    for (std::int64_t y = 0; y < dims.y; ++y)
      for (std::int64_t x = 0; x < dims.x; ++x) part.setValue(x, y, z, volume.value(lo.x + x, lo.y + y, lo.z + z));
  const GradientVolume block = buildGradientVolume(part, lo, volume.geometry());
  const GradientVolume box = whole.subBox(lo, dims);
  EXPECT_EQ(box.dataLo, lo);
  EXPECT_EQ(box.bytes(), gradientVolumeBytes(dims));
  for (std::int64_t x = 1; x < dims.x - 1; ++x) {  // away from the block's own edge
    EXPECT_NEAR(block.at<double>(x, 1, 1).x, 2.0 * static_cast<double>(lo.x + x), block.scale) << x;
    EXPECT_EQ(box.at<double>(x, 1, 1), whole.at<double>(lo.x + x, lo.y + 1, lo.z + 1)) << x;
  }
  EXPECT_THROW(whole.subBox(Index3(8, 0, 0), dims), Error);
}

TEST(Gradients, AutoTakesThePrecomputedVolumeWhereTheBudgetHoldsIt) {
  const Volume volume = fieldOf({10, 8, 7}, linear);
  const std::uint64_t needs = gradientVolumeBytes(volume.dims());
  EXPECT_EQ(needs, 10u * 8u * 7u * 8u);
  EXPECT_EQ(chooseGradient(GradientMethod::Auto, volume, needs), GradientMethod::Precomputed);
  EXPECT_EQ(chooseGradient(GradientMethod::Auto, volume, needs - 1), GradientMethod::Central);
  EXPECT_EQ(chooseGradient(GradientMethod::Trilinear, volume, 0), GradientMethod::Trilinear);
  EXPECT_EQ(chooseGradient(GradientMethod::Precomputed, volume, 0), GradientMethod::Precomputed);  // asked for
  EXPECT_GT(hostGradientBudget(), 0u);
}

TEST(Gradients, PrecomputedRefusesASparseVolumeByTheKey) {
  const Volume dense = fieldOf({16, 16, 16}, linear);
  const Volume sparse(dense.geometry(), std::make_shared<SparseField>(sparsify(dense)), Index3(0));
  EXPECT_EQ(chooseGradient(GradientMethod::Auto, sparse, ~std::uint64_t{0}), GradientMethod::Central);
  try {
    chooseGradient(GradientMethod::Precomputed, sparse, ~std::uint64_t{0});
    FAIL() << "precomputed on a sparse volume was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("effects.shading.gradient"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vl3
