// Brick planning: the smallest split of a block's owned region (a Decomposition with
// no ghosts: trilinear samples in [lo, hi] read voxels lo..hi only) that fits the device.
#include "vl3/render/bricks.hpp"

#include <cstring>
#include <sstream>

#include "vl3/error.hpp"

namespace vl3 {
namespace {

std::uint64_t bytesOf(const Index3& dims, std::size_t voxelBytes) {
  return static_cast<std::uint64_t>(dims.x) * static_cast<std::uint64_t>(dims.y) * static_cast<std::uint64_t>(dims.z) *
         voxelBytes;
}

bool fits(const Index3& dims, std::size_t voxelBytes, const BrickLimits& limits) {
  if (bytesOf(dims, voxelBytes) > limits.maxAllocation) return false;
  for (int a = 0; a < 3; ++a)
    if (limits.maxSide[a] > 0 && dims[a] > limits.maxSide[a]) return false;
  return true;
}

std::string mib(std::uint64_t bytes) {
  std::ostringstream text;
  text.precision(1);
  text << std::fixed << static_cast<double>(bytes) / (1024.0 * 1024.0) << " MiB";
  return text.str();
}

std::string dimsText(const Index3& dims) {
  return std::to_string(dims.x) + " x " + std::to_string(dims.y) + " x " + std::to_string(dims.z);
}

}  // namespace

BrickPlan::BrickPlan(const Block& block, std::size_t voxelBytes, const BrickLimits& limits, const std::string& device) {
  const Index3 dims = block.data.dims();
  const std::uint64_t total = bytesOf(dims, voxelBytes);
  // Resident bricks may use most of the device; the image and table need the rest.
  const std::uint64_t budget = limits.deviceMemory / 10 * 9;
  if (total > budget)
    fail(device, "block of " + dimsText(dims) + " voxels (" + mib(total) +
                     ") does not fit the device: " + mib(limits.deviceMemory) + " of device memory, " + mib(budget) +
                     " usable for volume data; use more ranks, --blocks, or a device with more memory");
  if (fits(dims, voxelBytes, limits)) {
    bricks_.push_back({block.extent.dataLo, dims, block.extent.ownedBox(), total});
    return;
  }
  const Index3 owned = block.extent.ownedHi - block.extent.ownedLo + Index3(1);
  const auto least = static_cast<int>(total / std::max<std::uint64_t>(limits.maxAllocation, 1)) + 1;
  for (int count = std::max(least, 2); count <= 1 << 16 && !split_; ++count) {
    std::optional<Decomposition> candidate;
    try {
      candidate.emplace(owned, count, 0);
    } catch (const Error&) {
      continue;  // this count does not divide the region; try the next
    }
    bool all = true;
    for (const auto& sub : candidate->blocks())
      all = all && fits(sub.ownedHi - sub.ownedLo + Index3(1), voxelBytes, limits);
    if (all) split_ = std::move(candidate);
  }
  if (!split_) {
    const std::string sideLimit =
        limits.maxSide[0] > 0
            ? ", 3D textures up to " + dimsText({limits.maxSide[0], limits.maxSide[1], limits.maxSide[2]})
            : "";
    fail(device, "cannot split a block of " + dimsText(dims) + " voxels into bricks that fit the device" +
                     " (largest allocation " + mib(limits.maxAllocation) + sideLimit + ")");
  }
  splitGeometry_ = block.global;
  splitGeometry_.dims = owned;
  splitGeometry_.origin = block.global.origin + glm::dvec3(block.extent.ownedLo) * block.global.spacing;
  const OwnedBox whole = block.extent.ownedBox();
  for (const auto& sub : split_->blocks()) {
    Brick brick;
    brick.dataLo = block.extent.ownedLo + sub.ownedLo;
    brick.dims = sub.ownedHi - sub.ownedLo + Index3(1);
    brick.box.lo = glm::dvec3(brick.dataLo);
    brick.box.hi = glm::dvec3(block.extent.ownedLo + sub.ownedHi);
    for (int a = 0; a < 3; ++a) brick.box.closedHi[a] = sub.lastOnAxis[a] && whole.closedHi[a];
    brick.bytes = bytesOf(brick.dims, voxelBytes);
    bricks_.push_back(brick);
  }
}

std::vector<int> BrickPlan::order(const Camera& camera) const {
  if (!split_) return {0};
  return split_->visibilityOrder(camera, splitGeometry_);
}

Volume BrickPlan::voxels(const Block& block, int i) const {
  if (!split_) return block.data;
  const Brick& brick = bricks_.at(static_cast<std::size_t>(i));
  Geometry geometry = block.data.geometry();
  geometry.dims = brick.dims;
  Volume out(geometry, block.data.type());
  const std::size_t size = voxelSize(block.data.type());
  const Index3 offset = brick.dataLo - block.extent.dataLo;
  const auto rowBytes = static_cast<std::size_t>(brick.dims.x) * size;
  for (std::int64_t z = 0; z < brick.dims.z; ++z)
    for (std::int64_t y = 0; y < brick.dims.y; ++y) {
      const auto src = block.data.linearIndex(offset.x, offset.y + y, offset.z + z);
      const auto dst = out.linearIndex(0, y, z);
      std::memcpy(out.mutableBytes() + static_cast<std::size_t>(dst) * size,
                  block.data.bytes() + static_cast<std::size_t>(src) * size, rowBytes);
    }
  return out;
}

}  // namespace vl3
