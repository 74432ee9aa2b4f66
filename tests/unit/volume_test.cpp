// Volumes: 64-bit sizes and indices, value ranges that skip non-finite voxels,
// and the synthetic sources against their formulas.
#include "vl3/volume.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "vl3/error.hpp"
#include "vl3/loaders/synthetic.hpp"

namespace vl3 {
namespace {

TEST(Volume, SixtyFourBitIndexing) {
  Geometry g;
  g.dims = {2048, 2048, 1024};  // 2^32 voxels: not allocated, only indexed
  EXPECT_EQ(checkedVoxelCount(g.dims, "test"), std::int64_t{1} << 32);
  // Indices past 2^31 and 2^32 - 1 at the last voxel: no 32-bit wrap anywhere.
  EXPECT_EQ(g.linearIndex(0, 0, 512), std::int64_t{1} << 31);
  EXPECT_EQ(g.linearIndex(2047, 2047, 1023), (std::int64_t{1} << 32) - 1);
  EXPECT_EQ(g.linearIndex(5, 3, 700), 5 + 2048 * (3 + 2048 * std::int64_t{700}));
  EXPECT_THROW(checkedVoxelCount({std::int64_t{1} << 40, std::int64_t{1} << 40, 1}, "test"), Error);
  EXPECT_THROW(checkedByteCount({std::int64_t{1} << 31, std::int64_t{1} << 31, 2}, VoxelType::Float64, "t"), Error);
}

TEST(Volume, RangeIgnoresNonFiniteVoxels) {
  Volume v(Geometry{{4, 1, 1}, {1, 1, 1}, {0, 0, 0}}, VoxelType::Float32);
  v.setValue(0, 0, 0, 2.0);
  v.setValue(1, 0, 0, std::numeric_limits<double>::quiet_NaN());
  v.setValue(2, 0, 0, -std::numeric_limits<double>::infinity());
  v.setValue(3, 0, 0, 7.0);
  const ValueRange r = computeRange(v);
  EXPECT_EQ(r.min, 2.0);
  EXPECT_EQ(r.max, 7.0);
  EXPECT_EQ(r.nonFiniteCount, 2);
}

TEST(Synthetic, MarschnerLobbMatchesItsFormula) {
  const Volume v = makeSyntheticVolume("marschner-lobb", {21, 21, 21}, VoxelType::Float64);
  for (std::int64_t i : {0, 5, 10, 17}) {
    const double x = 2.0 * i / 20.0 - 1.0, y = 2.0 * 3 / 20.0 - 1.0, z = 2.0 * 14 / 20.0 - 1.0;
    EXPECT_NEAR(v.value(i, 3, 14), marschnerLobb(x, y, z), 1e-12);
  }
  // The signal's closed form at the origin: (1 - 0 + 0.25 (1 + cos(12 pi))) / 2.5 = 0.6.
  EXPECT_NEAR(marschnerLobb(0.0, 0.0, 0.0), 0.6, 1e-12);
}

TEST(Synthetic, FieldFillsTheTypeRange) {
  const Volume v = makeSyntheticVolume("field", {32, 32, 32}, VoxelType::UInt16);
  const ValueRange r = computeRange(v);
  EXPECT_LT(r.min, 65535 * 0.25);
  EXPECT_GT(r.max, 65535 * 0.75);
  EXPECT_NEAR(v.value(3, 9, 27), std::round(syntheticField(3 / 31.0, 9 / 31.0, 27 / 31.0) * 65535), 0.5);
  EXPECT_THROW(makeSyntheticVolume("nope", {4, 4, 4}, VoxelType::UInt8), Error);
}

}  // namespace
}  // namespace vl3
