// Macro-cells classified for pre-integration: a cell is skipped only where every segment a
// sample in it can take, to neighbours as far as the largest step, adds exactly nothing.
#include "vl3/render/macro_cells.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"
#include "vl3/render/effects.hpp"

namespace vl3 {
namespace {

// A ball of 200 in a background of 20, 64^3 voxels: cells far from it hold only background.
Volume ballVolume() {
  const Index3 dims{64, 64, 64};
  Volume volume(Geometry{dims, {1, 1, 1}, {0, 0, 0}}, VoxelType::UInt8);
  for (std::int64_t z = 0; z < dims.z; ++z)
    for (std::int64_t y = 0; y < dims.y; ++y)
      for (std::int64_t x = 0; x < dims.x; ++x)
        volume.setValue(x, y, z, glm::length(glm::dvec3(x, y, z) - glm::dvec3(20.5)) < 8.0 ? 200.0 : 20.0);
  return volume;
}

// Transparent up to 100, then rising: the background is invisible, the ball and the values
// between it and the background are not.
TransferFunction hidingTheBackground() {
  return TransferFunction({{0, {0.2, 0.4, 1.0}}, {255, {1.0, 0.6, 0.2}}}, {{0, 0.0}, {100, 0.0}, {255, 0.6}}, 1.0);
}

std::int64_t emptyCells(const MacroCells& cells) {
  std::int64_t count = 0;
  for (const std::uint8_t flag : cells.emptyFlags()) count += flag != kSampleCell;
  return count;
}

TEST(MacroCells, PreIntegratedCellsHoldOnlySegmentsThatAddNothing) {
  const Volume volume = ballVolume();
  const TransferFunction tf = hidingTheBackground();
  const PreIntegratedTable table = buildPreIntegratedTable(tf, 1.0, 1.0);
  MacroCells plain(volume), preIntegrated(volume);
  plain.classify(buildSampleTable(tf, 1.0, 1.0));
  preIntegrated.classifyPreIntegrated(table);
  // The cells beside the ball's are hidden from plain samples, not from their segments.
  EXPECT_GT(emptyCells(preIntegrated), 0);
  EXPECT_LT(emptyCells(preIntegrated), emptyCells(plain));
  EXPECT_EQ(preIntegrated.emptyCount(), emptyCells(preIntegrated));

  // Every sample in a skipped cell, with neighbours up to the largest step away along the axes
  // and the diagonals (clamped into the volume, as the renderers sample them), is pre-integrated
  // to exactly nothing.
  const glm::dvec3 last(volume.dims() - Index3(1));
  const double reach = kMaxPreIntegratedStep;
  std::vector<glm::dvec3> steps;
  for (int a = 0; a < 3; ++a) {
    glm::dvec3 along(0.0);
    along[a] = reach;
    steps.push_back(along);
  }
  for (int signs = 0; signs < 4; ++signs)
    steps.push_back(reach * glm::dvec3(1, signs & 1 ? -1 : 1, signs & 2 ? -1 : 1));
  auto valueAt = [&](const glm::dvec3& p) {
    return static_cast<float>(test::trilinearAt(volume, glm::clamp(p, glm::dvec3(0.0), last)));
  };
  const Index3& grid = preIntegrated.grid();
  std::int64_t checked = 0;
  for (std::int64_t cz = 0; cz < grid.z; ++cz)
    for (std::int64_t cy = 0; cy < grid.y; ++cy)
      for (std::int64_t cx = 0; cx < grid.x; ++cx) {
        if (!preIntegrated.empty(cx, cy, cz)) continue;
        for (const double u : {0.25, 3.5, 7.75})
          for (const double v : {0.25, 3.5, 7.75})
            for (const double w : {0.25, 3.5, 7.75}) {
              const glm::dvec3 p = glm::dvec3(cx, cy, cz) * double(kMacroCellSize) + glm::dvec3(u, v, w);
              if (glm::any(glm::greaterThan(p, last))) continue;
              for (const glm::dvec3& step : steps)
                for (const double direction : {1.0, -1.0}) {
                  const glm::vec4 c = preIntegratedSample<float>(table, valueAt(p - direction * step), valueAt(p),
                                                                 valueAt(p + direction * step));
                  ASSERT_EQ(c, glm::vec4(0.0f))
                      << "cell " << cx << " " << cy << " " << cz << " at " << p.x << " " << p.y << " " << p.z;
                  ++checked;
                }
            }
      }
  EXPECT_GT(checked, 1000);
}

// A transfer function that hides nothing leaves no cell to skip; one that hides everything, all.
TEST(MacroCells, PreIntegratedCellsFollowTheTable) {
  const Volume volume = ballVolume();
  MacroCells cells(volume);
  cells.classifyPreIntegrated(buildPreIntegratedTable(TransferFunction::ramp(0, 255, 0.5), 1.0, 1.0));
  EXPECT_EQ(cells.emptyCount(), 0);  // the ramp is zero at 0 alone, and every voxel is 20 or more
  cells.classifyPreIntegrated(
      buildPreIntegratedTable(TransferFunction({{0, {1, 1, 1}}}, {{0, 0.0}, {255, 0.0}}, 1.0), 1.0, 1.0));
  EXPECT_EQ(cells.emptyCount(), cells.grid().x * cells.grid().y * cells.grid().z);
}

}  // namespace
}  // namespace vl3
