// Equal-block decomposition for any block count, exact visibility order, and
// block extraction with ghost layers.
#include "vl3/decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <tuple>

#include "vl3/error.hpp"

namespace vl3 {
namespace {

// Cells along an axis: the intervals between voxel planes that blocks divide.
std::int64_t cellsOn(const Index3& dims, int axis) { return std::max<std::int64_t>(dims[axis] - 1, 1); }

// Picks the grid gx*gy*gz = blocks whose blocks have the least surface (closest to cubes).
Index3 chooseGrid(const Index3& dims, int blocks) {
  Index3 best{0};
  double bestCost = std::numeric_limits<double>::infinity();
  for (int gx = 1; gx <= blocks; ++gx) {
    if (blocks % gx) continue;
    for (int gy = 1; gy <= blocks / gx; ++gy) {
      if ((blocks / gx) % gy) continue;
      const int gz = blocks / gx / gy;
      const Index3 grid{gx, gy, gz};
      bool fits = true;
      for (int a = 0; a < 3; ++a) fits = fits && grid[a] <= cellsOn(dims, a) && (grid[a] == 1 || dims[a] > 1);
      if (!fits) continue;
      const double bx = double(cellsOn(dims, 0)) / gx, by = double(cellsOn(dims, 1)) / gy,
                   bz = double(cellsOn(dims, 2)) / gz;
      const double cost = bx * by + by * bz + bx * bz;
      if (cost < bestCost) {
        bestCost = cost;
        best = grid;
      }
    }
  }
  if (bestCost == std::numeric_limits<double>::infinity())
    fail("decomposition", "cannot split a volume of " + std::to_string(dims.x) + " x " + std::to_string(dims.y) +
                              " x " + std::to_string(dims.z) + " voxels into " + std::to_string(blocks) + " blocks");
  return best;
}

// Slab of `planes` (b_0 < ... < b_g) that holds coordinate c, -1 below and g above.
std::int64_t slabOf(const std::vector<std::int64_t>& planes, double c) {
  const auto slabs = static_cast<std::int64_t>(planes.size()) - 1;
  if (c < static_cast<double>(planes.front())) return -1;
  if (c > static_cast<double>(planes.back())) return slabs;
  for (std::int64_t s = 0; s < slabs; ++s)
    if (c < static_cast<double>(planes[static_cast<std::size_t>(s) + 1])) return s;
  return slabs - 1;
}

}  // namespace

OwnedBox BlockExtent::ownedBox() const { return OwnedBox{glm::dvec3(ownedLo), glm::dvec3(ownedHi), lastOnAxis}; }

Decomposition::Decomposition(const Index3& dims, int blocks, int ghost) {
  checkedVoxelCount(dims, "decomposition");
  if (blocks < 1) fail("decomposition", "block count must be at least 1, got " + std::to_string(blocks));
  grid_ = chooseGrid(dims, blocks);
  for (int a = 0; a < 3; ++a) {
    const std::int64_t cells = dims[a] - 1;
    for (std::int64_t j = 0; j <= grid_[a]; ++j) splits_[a].push_back(cells > 0 ? j * cells / grid_[a] : 0);
  }
  for (std::int64_t z = 0; z < grid_.z; ++z)
    for (std::int64_t y = 0; y < grid_.y; ++y)
      for (std::int64_t x = 0; x < grid_.x; ++x) {
        BlockExtent block;
        block.id = static_cast<int>(blocks_.size());
        block.gridCoord = {x, y, z};
        for (int a = 0; a < 3; ++a) {
          const auto j = static_cast<std::size_t>(block.gridCoord[a]);
          block.ownedLo[a] = splits_[a][j];
          block.ownedHi[a] = splits_[a][j + 1];
          block.lastOnAxis[a] = block.gridCoord[a] == grid_[a] - 1;
          block.dataLo[a] = std::max<std::int64_t>(0, block.ownedLo[a] - ghost);
          block.dataHi[a] = std::min<std::int64_t>(dims[a] - 1, block.ownedHi[a] + ghost);
        }
        blocks_.push_back(block);
      }
}

std::vector<int> Decomposition::visibilityOrder(const Camera& camera, const Geometry& geometry) const {
  // Per axis, a slab's key is its distance (in slabs) from the camera's slab; for an
  // orthographic camera, its rank along the view direction. Sorting blocks by the keys
  // lexicographically is a valid front-to-back order for grids of convex blocks.
  std::vector<std::int64_t> keys[3];
  for (int a = 0; a < 3; ++a) {
    const auto slabs = static_cast<std::int64_t>(splits_[a].size()) - 1;
    if (camera.projection == Projection::Perspective) {
      const double c = (camera.eye[a] - geometry.origin[a]) / geometry.spacing[a];
      const std::int64_t cs = slabOf(splits_[a], c);
      for (std::int64_t s = 0; s < slabs; ++s) keys[a].push_back(std::abs(s - cs));
    } else {
      const double d = camera.target[a] - camera.eye[a];
      for (std::int64_t s = 0; s < slabs; ++s) keys[a].push_back(d < 0 ? slabs - 1 - s : s);
    }
  }
  std::vector<int> order(blocks_.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  auto key = [&](int id) {
    const auto& g = blocks_[static_cast<std::size_t>(id)].gridCoord;
    return std::make_tuple(keys[0][static_cast<std::size_t>(g.x)], keys[1][static_cast<std::size_t>(g.y)],
                           keys[2][static_cast<std::size_t>(g.z)]);
  };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key(a) < key(b); });
  return order;
}

Block extractBlock(const Volume& volume, const Decomposition& decomposition, int id) {
  const BlockExtent& extent = decomposition.blocks().at(static_cast<std::size_t>(id));
  Block block{extent, Volume(), volume.geometry()};
  const Index3 dims = extent.dataHi - extent.dataLo + Index3(1);
  if (dims == volume.dims()) {
    block.data = volume;  // shares storage
    return block;
  }
  const Geometry local = regionGeometry(volume.geometry(), extent.dataLo, extent.dataHi);
  if (volume.sparse()) {  // blocks of a sparse volume share its pages
    block.data = Volume(local, volume.sparseShared(), volume.sparseOffset() + extent.dataLo);
    return block;
  }
  block.data = Volume(local, volume.type());
  const std::size_t size = voxelSize(volume.type());
  const auto rowBytes = static_cast<std::size_t>(dims.x) * size;
  for (std::int64_t z = 0; z < dims.z; ++z)
    for (std::int64_t y = 0; y < dims.y; ++y) {
      const auto src = volume.linearIndex(extent.dataLo.x, extent.dataLo.y + y, extent.dataLo.z + z);
      const auto dst = block.data.linearIndex(0, y, z);
      std::memcpy(block.data.mutableBytes() + static_cast<std::size_t>(dst) * size,
                  volume.bytes() + static_cast<std::size_t>(src) * size, rowBytes);
    }
  return block;
}

}  // namespace vl3
