// Builds per-cell value ranges, slabs of cells on all cores. A cell's range covers every
// voxel that trilinear interpolation can read for a sample in it, so skipping is exact.
#include "vl3/render/macro_cells.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include "vl3/render/effects.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {
namespace {

// Runs body(z) for z in [0, count) on up to all cores (core has no TBB).
template <class Body>
void parallelFor(std::int64_t count, const Body& body) {
  const auto threads = std::max<std::int64_t>(1, std::min<std::int64_t>(count, std::thread::hardware_concurrency()));
  std::atomic<std::int64_t> next{0};
  auto work = [&] {
    for (std::int64_t z; (z = next++) < count;) body(z);
  };
  std::vector<std::thread> pool;
  for (std::int64_t t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& thread : pool) thread.join();
}

}  // namespace

MacroCells::MacroCells(const Volume& data) {
  if (const SparseField* field = data.sparse()) {  // cells are the field's pages, on its own lattice
    field->pageRanges(min_, max_, grid_);
    tiles_ = field->tilePages();
    emptyFlags_.assign(min_.size(), 0);
    return;
  }
  const Index3& n = data.dims();
  for (int a = 0; a < 3; ++a) grid_[a] = std::max<std::int64_t>(1, (n[a] - 1 + kMacroCellSize - 1) / kMacroCellSize);
  const auto cells = static_cast<std::size_t>(grid_.x * grid_.y * grid_.z);
  min_.assign(cells, std::numeric_limits<float>::infinity());
  max_.assign(cells, -std::numeric_limits<float>::infinity());
  emptyFlags_.assign(cells, 0);
  dispatchVoxelType(data.type(), [&](auto tag) {
    using T = typename decltype(tag)::type;
    const T* voxels = data.voxels<T>();
    parallelFor(grid_.z, [&](std::int64_t cz) {
      for (std::int64_t cy = 0; cy < grid_.y; ++cy)
        for (std::int64_t cx = 0; cx < grid_.x; ++cx) {
          const Index3 cell{cx, cy, cz};
          Index3 lo, hi;
          for (int a = 0; a < 3; ++a) {
            lo[a] = std::max<std::int64_t>(0, cell[a] * kMacroCellSize - 1);
            hi[a] = std::min<std::int64_t>(n[a] - 1, (cell[a] + 1) * kMacroCellSize + 1);
          }
          float vmin = std::numeric_limits<float>::infinity(), vmax = -vmin;
          for (std::int64_t z = lo.z; z <= hi.z; ++z)
            for (std::int64_t y = lo.y; y <= hi.y; ++y)
              for (std::int64_t x = lo.x; x <= hi.x; ++x) {
                const auto v = static_cast<float>(voxels[data.linearIndex(x, y, z)]);
                if constexpr (isFloatVoxel<T>) {
                  if (!std::isfinite(v)) continue;
                }
                vmin = std::min(vmin, v);
                vmax = std::max(vmax, v);
              }
          const auto index = static_cast<std::size_t>(cx + grid_.x * (cy + grid_.y * cz));
          min_[index] = vmin;
          max_[index] = vmax;
        }
    });
  });
}

void MacroCells::classify(const SampleTable& table) {
  emptyCount_ = 0;
  for (std::size_t i = 0; i < emptyFlags_.size(); ++i) {
    const bool noFinite = min_[i] > max_[i];
    // A cell of one value samples exactly that value: its own table entry decides, with no
    // widening for rounding (background pages of sparse data are the common case).
    const bool hidden =
        min_[i] == max_[i] ? table.lookup(min_[i]) == glm::vec4(0.0f) : !table.anyVisible(min_[i], max_[i]);
    const bool empty = noFinite || hidden;
    emptyFlags_[i] = !empty ? kSampleCell : (!tiles_.empty() && tiles_[i] ? kSkipTile : kSkipCell);
    emptyCount_ += empty;
  }
}

void MacroCells::classifyPreIntegrated(const PreIntegratedTable& table) {
  emptyCount_ = 0;
  for (std::int64_t cz = 0; cz < grid_.z; ++cz)
    for (std::int64_t cy = 0; cy < grid_.y; ++cy)
      for (std::int64_t cx = 0; cx < grid_.x; ++cx) {
        // The values of the cell and the 26 around it (cells with no finite voxel add none).
        float vmin = std::numeric_limits<float>::infinity(), vmax = -vmin;
        for (std::int64_t z = std::max<std::int64_t>(0, cz - 1); z <= std::min(grid_.z - 1, cz + 1); ++z)
          for (std::int64_t y = std::max<std::int64_t>(0, cy - 1); y <= std::min(grid_.y - 1, cy + 1); ++y)
            for (std::int64_t x = std::max<std::int64_t>(0, cx - 1); x <= std::min(grid_.x - 1, cx + 1); ++x) {
              const auto around = static_cast<std::size_t>(x + grid_.x * (y + grid_.y * z));
              vmin = std::min(vmin, min_[around]);
              vmax = std::max(vmax, max_[around]);
            }
        const auto index = static_cast<std::size_t>(cx + grid_.x * (cy + grid_.y * cz));
        const bool empty = vmin > vmax || !table.anyVisible(vmin, vmax);
        emptyFlags_[index] = !empty ? kSampleCell : (!tiles_.empty() && tiles_[index] ? kSkipTile : kSkipCell);
        emptyCount_ += empty;
      }
}

}  // namespace vl3
