// Decomposition: any block count splits the volume into blocks that tile it
// exactly, and the visibility order is front to back for every camera.
#include "vl3/decomposition.hpp"

#include <gtest/gtest.h>

#include <set>

#include "vl3/error.hpp"
#include "vl3/render/sampling.hpp"

namespace vl3 {
namespace {

TEST(Decomposition, TilesTheVolumeForAnyBlockCount) {
  const Index3 dims{37, 29, 23};
  for (int n : {1, 2, 3, 5, 6, 7, 8, 12, 13, 27}) {
    const Decomposition d(dims, n);
    ASSERT_EQ(static_cast<int>(d.blocks().size()), n) << n;
    EXPECT_EQ(d.grid().x * d.grid().y * d.grid().z, n);
    // Every voxel-space cell centre belongs to exactly one owned box.
    for (double x = 0.5; x < 36.0; x += 3.0)
      for (double y = 0.5; y < 28.0; y += 2.0)
        for (double z = 0.5; z < 22.0; z += 2.0) {
          int owners = 0;
          for (const auto& block : d.blocks()) owners += block.ownedBox().contains({x, y, z});
          ASSERT_EQ(owners, 1) << "n=" << n << " at " << x << "," << y << "," << z;
        }
  }
}

TEST(Decomposition, BlockSizesDifferByAtMostOneVoxelPerAxis) {
  const Decomposition d({101, 64, 64}, 7);
  std::set<std::int64_t> widths;
  for (const auto& block : d.blocks()) widths.insert(block.ownedHi.x - block.ownedLo.x);
  EXPECT_LE(*widths.rbegin() - *widths.begin(), 1);
}

TEST(Decomposition, GhostLayersStayInsideTheVolume) {
  const Decomposition d({20, 20, 20}, 8, 2);
  for (const auto& b : d.blocks())
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(b.dataLo[a], 0);
      EXPECT_LE(b.dataHi[a], 19);
      EXPECT_EQ(b.dataLo[a], std::max<std::int64_t>(0, b.ownedLo[a] - 2));
    }
}

TEST(Decomposition, RejectsMoreBlocksThanCells) {
  EXPECT_THROW(Decomposition({3, 1, 1}, 5), Error);
  EXPECT_THROW(Decomposition({8, 8, 8}, 0), Error);
}

// A block A must precede B whenever some ray from the eye meets A before B.
void expectFrontToBack(const Decomposition& d, const Camera& camera, const Geometry& geometry) {
  const auto order = d.visibilityOrder(camera, geometry);
  std::vector<int> rank(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) rank[static_cast<std::size_t>(order[i])] = static_cast<int>(i);
  const RayGenerator rays(camera, 24, 24);
  for (int py = 0; py < 24; ++py)
    for (int px = 0; px < 24; ++px) {
      const LatticeRay ray = toLattice(rays.ray(px, py), geometry, 0.05, 0.0);
      int previous = -1;
      for (std::int64_t k = 0; k < 20000; ++k) {
        const glm::dvec3 p = samplePosition(ray, k);
        for (const auto& block : d.blocks())
          if (block.ownedBox().contains(p)) {
            EXPECT_GE(rank[static_cast<std::size_t>(block.id)], previous) << "pixel " << px << "," << py;
            previous = std::max(previous, rank[static_cast<std::size_t>(block.id)]);
          }
      }
    }
}

TEST(Decomposition, VisibilityOrderFromEverySideAndOnASplitPlane) {
  Geometry geometry;
  geometry.dims = {17, 13, 11};
  const Decomposition d(geometry.dims, 8);
  for (double az : {10.0, 100.0, 190.0, 280.0})
    for (double el : {-50.0, 15.0, 60.0}) expectFrontToBack(d, orbitCamera(geometry, az, el, 1.0), geometry);
  Camera inside = orbitCamera(geometry, 0, 0, 1.0);
  inside.eye = {static_cast<double>(d.splits(0)[1]), 3.0, 4.0};  // exactly on a split plane
  inside.target = {16.0, 12.0, 10.0};
  expectFrontToBack(d, inside, geometry);
  Camera ortho = orbitCamera(geometry, 135.0, -20.0, 1.0, Projection::Orthographic);
  expectFrontToBack(d, ortho, geometry);
}

}  // namespace
}  // namespace vl3
