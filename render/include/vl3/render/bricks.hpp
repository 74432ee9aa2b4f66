// Bricks, for device backends: a block too large for one device allocation (or 3D
// texture) is split into sub-blocks that each fit, all resident, crossed in visibility order.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "vl3/decomposition.hpp"

namespace vl3 {

// What one device accepts: bytes per allocation, bytes in all, and (for textures or
// images) voxels per side; a side limit of 0 means none.
struct BrickLimits {
  std::uint64_t maxAllocation = 0;
  std::uint64_t deviceMemory = 0;
  std::int64_t maxSide[3] = {0, 0, 0};
};

struct Brick {
  Index3 dataLo{0};  // global index of the first stored voxel
  Index3 dims{1};    // stored voxels
  OwnedBox box;      // the samples this brick integrates, global index space
  std::uint64_t bytes = 0;
};

class BrickPlan {
 public:
  // Splits the block so every brick holds at most limits.maxAllocation bytes of
  // voxelBytes-sized voxels and fits the side limits. Throws vl3::Error giving the
  // sizes and limits when the whole cannot be resident on `device` (named in it).
  BrickPlan(const Block& block, std::size_t voxelBytes, const BrickLimits& limits, const std::string& device);
  const std::vector<Brick>& bricks() const { return bricks_; }
  // Brick indices front to back for this camera.
  std::vector<int> order(const Camera& camera) const;
  // The voxels of brick i, copied out of the block (brick 0 of a one-brick plan shares them).
  Volume voxels(const Block& block, int i) const;

 private:
  std::optional<Decomposition> split_;  // absent: one brick, the whole block
  Geometry splitGeometry_;
  std::vector<Brick> bricks_;
};

}  // namespace vl3
