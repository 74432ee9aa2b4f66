// Sparse volumes on every backend: the sparse form and the same volume densified render
// identically (1e-5), blocks of a sparse volume blend to the whole, and the tree skips.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "test_support.hpp"
#include "vl3/loaders/synthetic.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {
namespace {

// Mostly background 0: two smooth blobs, a constant slab at 0.3 (whole pages of one non-zero
// value) and a NaN voxel inside a blob, on an odd-sized anisotropic grid.
Volume sparseScene() {
  Geometry geometry;
  geometry.dims = {53, 46, 41};
  geometry.spacing = {1.0, 1.1, 0.9};
  Volume volume(geometry, VoxelType::Float32);
  for (std::int64_t z = 0; z < geometry.dims.z; ++z)
    for (std::int64_t y = 0; y < geometry.dims.y; ++y)
      for (std::int64_t x = 0; x < geometry.dims.x; ++x) {
        const glm::dvec3 p(x, y, z);
        double v = 0.0;
        for (const glm::dvec3 centre : {glm::dvec3(14, 15, 12), glm::dvec3(38, 30, 27)}) {
          const double r = glm::length(p - centre) / 9.0;
          if (r < 1.0)
            v = std::max(v, (1.0 - r) * (0.6 + 0.4 * marschnerLobb(x / 26.0 - 1, y / 23.0 - 1, z / 20.0 - 1)));
        }
        if (x >= 40 && y < 16 && z >= 8 && z < 32) v = 0.3;
        volume.setValue(x, y, z, v);
      }
  volume.setValue(14, 15, 12, std::nan(""));
  return volume;
}

TransferFunction sparseTf() {
  return TransferFunction({{0.0, {0.2, 0.4, 1.0}}, {1.0, {1.0, 0.5, 0.1}}}, {{0.0, 0.0}, {0.05, 0.0}, {1.0, 0.7}},
                          std::nullopt);
}

Volume asSparse(const Volume& dense) {
  auto field = std::make_shared<SparseField>(sparsify(dense));
  return Volume(dense.geometry(), field, Index3(0));
}

TEST(SparseField, DensifiesBackToTheSameVoxels) {
  const Volume dense = sparseScene();
  const SparseField field = sparsify(dense);
  const Volume back = densify(field);
  std::int64_t differing = 0;
  for (std::int64_t i = 0; i < dense.voxelCount(); ++i) {
    const float a = dense.voxels<float>()[i], b = back.voxels<float>()[i];
    differing += !(a == b || (std::isnan(a) && std::isnan(b)));
  }
  EXPECT_EQ(differing, 0);
  // Bricks only where pages hold structure (or touch it): the slab's inside stays constant.
  EXPECT_GT(field.brickCount(), 0);
  EXPECT_LT(field.brickCount(), field.pageCount() / 2);
  // Interpolated values agree with dense trilinear interpolation anywhere inside.
  const glm::dvec3 p(13.25, 17.5, 10.75);
  const auto i = glm::i64vec3(glm::floor(p));
  const glm::dvec3 f = p - glm::dvec3(i);
  double expected = 0;
  for (int c = 0; c < 8; ++c) {
    const Index3 o(c & 1, (c >> 1) & 1, (c >> 2) & 1);
    const double w = (o.x ? f.x : 1 - f.x) * (o.y ? f.y : 1 - f.y) * (o.z ? f.z : 1 - f.z);
    expected += w * dense.value(i.x + o.x, i.y + o.y, i.z + o.z);
  }
  EXPECT_NEAR(field.sample(p), expected, 1e-12);
}

TEST(SparseField, RestrictionKeepsOnlyTheWindowARegionReads) {
  const SparseField field = sparsify(sparseScene());  // 53 x 46 x 41 points: 7 x 6 x 5 pages
  Index3 origin(-1);
  const SparseField corner = field.restrictedTo({0, 0, 0}, {20, 45, 40}, origin);
  EXPECT_EQ(origin, Index3(0));
  EXPECT_LT(corner.brickCount(), field.brickCount());
  for (const glm::dvec3 p : {glm::dvec3(13.25, 17.5, 10.75), glm::dvec3(19.9, 3.2, 40.0), glm::dvec3(0, 0, 0)})
    EXPECT_EQ(corner.sample(p), field.sample(p));
  // A region inside: the window holds the pages whose points 8p .. 8p + 8, one wider on each
  // side, meet the region (x: pages 3-5, y: 1-4, z: 1-3), and its tables only those.
  const SparseField inside = field.restrictedTo({26, 17, 10}, {44, 33, 30}, origin);
  EXPECT_EQ(origin, Index3(24, 8, 8));
  EXPECT_EQ(inside.geometry().dims, Index3(49, 41, 33) - origin);
  EXPECT_EQ(inside.pageCount(), 3 * 4 * 3);
  EXPECT_LT(inside.brickCount(), field.brickCount());
  for (const glm::dvec3 p :
       {glm::dvec3(26, 17, 10), glm::dvec3(31.3, 24.6, 19.9), glm::dvec3(44, 33, 30), glm::dvec3(38.5, 30.25, 27.75)}) {
    EXPECT_EQ(inside.sample(p - glm::dvec3(origin)), field.sample(p)) << p.x << " " << p.y << " " << p.z;
    EXPECT_EQ(inside.pointValue(Index3(p) - origin), field.pointValue(Index3(p)));
  }
}

class SparseBackends : public ::testing::TestWithParam<std::string> {};

TEST_P(SparseBackends, SparseRendersAsItsDensifiedVolume) {
  const std::string backend = GetParam();
  const Volume dense = sparseScene();
  const Volume sparse = asSparse(dense);
  const TransferFunction tf = sparseTf();
  for (const auto& [cameraName, camera] : test::standardCameras(dense.geometry())) {
    const Image a = test::renderVolume(backend, dense, camera, tf, 64, 56, 0.8, 1, 1.0);
    ASSERT_TRUE(test::showsSomething(a, 20)) << cameraName;
    const Image b = test::renderVolume(backend, sparse, camera, tf, 64, 56, 0.8, 1, 1.0);
    EXPECT_LE(test::compareImages(a, b).maxAbsFloat, 1e-5) << cameraName;
    // Blocks of a sparse volume share its pages and blend to the whole.
    const Image split = test::renderVolume(backend, sparse, camera, tf, 64, 56, 0.8, 3, 1.0);
    EXPECT_LE(test::compareImages(a, split).maxAbsFloat, 1e-5) << cameraName << ", 3 blocks";
  }
}

TEST_P(SparseBackends, BlocksHoldingTheirOwnWindowBlendToTheWhole) {
  const std::string backend = GetParam();
  const Volume sparse = asSparse(sparseScene());
  const TransferFunction tf = sparseTf();
  for (const auto& [cameraName, camera] : test::standardCameras(sparse.geometry())) {
    const Image whole = test::renderVolume(backend, sparse, camera, tf, 64, 56, 0.8, 1, 1.0);
    ASSERT_TRUE(test::showsSomething(whole, 20)) << cameraName;
    for (const int blocks : {2, 5}) {
      const Image split = test::renderWindowedBlocks(backend, sparse, camera, tf, 64, 56, 0.8, blocks);
      EXPECT_LE(test::compareImages(whole, split).maxAbsFloat, 1e-5) << cameraName << ", " << blocks << " blocks";
    }
  }
}

TEST_P(SparseBackends, SkipsInactivePagesAndCountsThem) {
  const std::string backend = GetParam();
  const Volume dense = sparseScene();
  const Camera camera = test::standardCameras(dense.geometry()).front().camera;
  const TransferFunction tf = sparseTf();
  const auto sparseFrame = test::renderTimed(backend, asSparse(dense), camera, tf);
  const auto& counters = sparseFrame.timer.counters();
  EXPECT_GT(counters.at("samples"), 0.0);
  EXPECT_GT(counters.at("macrocells_skipped"), 0.0);
  if (backend == "reference") {  // the reference skips nothing on dense data: the tree saves samples
    const auto denseFrame = test::renderTimed(backend, dense, camera, tf);
    EXPECT_LT(counters.at("samples"), 0.9 * denseFrame.timer.counters().at("samples"));
  }
  // Every backend splits its skips by page kind: constant tiles and bricks the table hides.
  ASSERT_EQ(counters.count("tiles_skipped"), 1u);
  EXPECT_GT(counters.at("tiles_skipped"), 0.0);
  EXPECT_EQ(counters.at("tiles_skipped") + counters.at("leaves_skipped"), counters.at("macrocells_skipped"));
  // Every backend but the oracle walks the render layer's macro-cells (CellWalk, or a kernel's
  // mirror of it) from the same cell flags, so it skips what tbb's walk skips.
  const auto compiled = test::compiledBackends();
  if (backend != "reference" && backend != "tbb" && std::count(compiled.begin(), compiled.end(), "tbb")) {
    const auto tbbCounters = test::renderTimed("tbb", asSparse(dense), camera, tf).timer.counters();
    EXPECT_EQ(counters.at("macrocells_skipped"), tbbCounters.at("macrocells_skipped"));
    EXPECT_EQ(counters.at("tiles_skipped"), tbbCounters.at("tiles_skipped"));
  }
}

TEST_P(SparseBackends, FilteredInterpolationIsRefused) {
  const Volume sparse = asSparse(sparseScene());
  const Camera camera = test::standardCameras(sparse.geometry()).front().camera;
  test::expectErrorMentioning(
      [&] {
        test::renderVolume(GetParam(), sparse, camera, sparseTf(), 16, 16, 1.0, 1, 0.999, Interpolation::Filtered);
      },
      {"sparse", "--interpolation exact"});
}

INSTANTIATE_TEST_SUITE_P(AllBackends, SparseBackends, ::testing::ValuesIn(test::availableBackends()),
                         [](const auto& test) { return test.param; });

}  // namespace
}  // namespace vl3
