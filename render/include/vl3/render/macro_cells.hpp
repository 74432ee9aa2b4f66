// Macro-cells for empty-space skipping, shared by the backends: the value range of every
// 8^3 cell (plus a voxel of padding); which cells are empty is decided per render.
#pragma once
#include <algorithm>
#include <cstdint>
#include <glm/glm.hpp>
#include <limits>
#include <vector>

#include "vl3/render/transfer_function.hpp"
#include "vl3/volume.hpp"

namespace vl3 {

struct PreIntegratedTable;

inline constexpr int kMacroCellSize = 8;
// The largest step, in voxels on any axis, at which classifyPreIntegrated's cells hold.
inline constexpr float kMaxPreIntegratedStep = kMacroCellSize - 1;

// A cell's byte in emptyFlags(): what a walk does there. Skipped constant tiles of a sparse
// field are marked apart, so walks count them from the byte they already read.
enum CellFlag : std::uint8_t { kSampleCell = 0, kSkipCell = 1, kSkipTile = 3 };

class MacroCells {
 public:
  MacroCells() = default;
  // A sparse volume's cells are its field's pages, over the whole field (its own lattice).
  explicit MacroCells(const Volume& data);

  // Marks the cells whose whole value range maps to zero alpha in `table`.
  void classify(const SampleTable& table);
  // Marks the cells where every pre-integrated sample adds exactly nothing: the table is zero
  // for every segment between values of the cell and of the cells around it, where a sample's
  // neighbours lie while the ray's step is at most kMaxPreIntegratedStep voxels on each axis
  // (beyond that a ray must not skip these cells).
  void classifyPreIntegrated(const PreIntegratedTable& table);

  const Index3& grid() const { return grid_; }
  bool empty(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return emptyFlags_[static_cast<std::size_t>(x + grid_.x * (y + grid_.y * z))] != 0;
  }
  std::int64_t emptyCount() const { return emptyCount_; }
  // One byte per cell, x fastest: a CellFlag, non-zero where the cell is empty (for upload
  // to a device).
  const std::vector<std::uint8_t>& emptyFlags() const { return emptyFlags_; }
  // Whether the cells are a sparse field's pages with its constant tiles known: then skipped
  // tiles are flagged kSkipTile and counted apart (tiles_skipped, leaves_skipped).
  bool marksTiles() const { return !tiles_.empty(); }

 private:
  Index3 grid_{0};
  std::vector<float> min_, max_;     // +inf/-inf for cells with no finite voxel
  std::vector<std::uint8_t> tiles_;  // sparse fields: 1 where the page is a constant tile
  std::vector<std::uint8_t> emptyFlags_;
  std::int64_t emptyCount_ = 0;
};

// Walks the macro-cells a ray crosses, front to back, in units of the sample index
// j of p(j) = start + j * delta (an incremental 3D DDA). Samples near a face may be
// credited to the neighbouring cell; the cells' one-voxel padding makes that safe.
class CellWalk {
 public:
  // Over a grid of cells with their CellFlag bytes (x fastest), from p(0) for `count` samples.
  CellWalk(const Index3& grid, const std::uint8_t* flags, const glm::vec3& start, const glm::vec3& delta,
           std::int64_t count)
      : grid_(grid), flags_(flags), count_(count) {
    const float cellSize = static_cast<float>(kMacroCellSize);
    const std::int64_t strides[3] = {1, grid.x, grid.x * grid.y};
    for (int a = 0; a < 3; ++a) {
      const std::int64_t last = grid[a] - 1;
      cell_[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(start[a] / cellSize), 0, last);
      index_ += cell_[a] * strides[a];
      if (delta[a] == 0.0f) {
        next_[a] = step_[a] = std::numeric_limits<float>::infinity();
        direction_[a] = 0;
        continue;
      }
      direction_[a] = delta[a] > 0.0f ? 1 : -1;
      stride_[a] = direction_[a] * strides[a];
      const auto face = static_cast<float>((delta[a] > 0.0f ? cell_[a] + 1 : cell_[a]) * kMacroCellSize);
      next_[a] = (face - start[a]) / delta[a];
      step_[a] = cellSize / std::abs(delta[a]);
    }
  }

  // The cell's linear index is kept as the walk steps, so a test costs one load.
  std::int64_t cellIndex() const { return index_; }
  std::uint8_t flag() const { return flags_[index_]; }
  bool empty() const { return flag() != kSampleCell; }

  // The last sample index inside the current cell (may precede the current sample; every
  // index before sample 0 reads as -1, which is all the callers tell apart). Called once
  // per cell, so it is inlined and needs no floor for negative numbers.
  [[gnu::always_inline]] std::int64_t lastSample() const {
    const float exit = std::min({next_[0], next_[1], next_[2]});
    if (exit >= static_cast<float>(count_)) return count_ - 1;
    return exit < 0.0f ? -1 : static_cast<std::int64_t>(exit);
  }

  // Steps into the next cell along the ray; at the grid's edge the axis stops stepping.
  [[gnu::always_inline]] void advance() {
    const int a = next_[0] <= next_[1] ? (next_[0] <= next_[2] ? 0 : 2) : (next_[1] <= next_[2] ? 1 : 2);
    const std::int64_t moved = cell_[a] + direction_[a];
    if (moved < 0 || moved >= grid_[a]) {
      next_[a] = std::numeric_limits<float>::infinity();
      return;
    }
    cell_[a] = moved;
    index_ += stride_[a];
    next_[a] += step_[a];
  }

 private:
  Index3 grid_;
  const std::uint8_t* flags_;
  std::int64_t count_;
  std::int64_t index_ = 0;
  std::int64_t stride_[3] = {0, 0, 0};
  std::int64_t cell_[3] = {0, 0, 0};
  int direction_[3] = {0, 0, 0};
  float next_[3] = {0, 0, 0};  // sample index at which the ray leaves the cell, per axis
  float step_[3] = {0, 0, 0};  // sample indices per cell, per axis
};

}  // namespace vl3
