// Macro-cells for empty-space skipping, shared by the backends: the value range of every
// 8^3 cell (plus a voxel of padding); which cells are empty is decided per render.
#pragma once
#include <cstdint>
#include <vector>

#include "vl3/render/transfer_function.hpp"
#include "vl3/volume.hpp"

namespace vl3 {

inline constexpr int kMacroCellSize = 8;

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

}  // namespace vl3
