// vl3's sparse and multi-level storage (docs/sparse.md): levels of 8^3-cell pages, each a
// constant (a VDB tile or background, or NaN where an AMR level has no data) or a 9^3 brick.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "vl3/volume.hpp"

namespace vl3 {

// Cells per page edge: the macro-cell size, so pages are the cells empty space is skipped by.
inline constexpr int kPageCells = 8;
// A brick holds the 9^3 points its page's cells interpolate between (its high faces are the
// neighbours' first points), so one sample reads one brick.
inline constexpr int kBrickSide = kPageCells + 1;
inline constexpr int kBrickVoxels = kBrickSide * kBrickSide * kBrickSide;

// One level's lattice, placed against the global one (the finest level's, that rays sample):
// level index q = global index * scale + offset.
struct SparseLevel {
  Index3 dims{2};
  glm::dvec3 scale{1.0}, offset{0.0};
  Index3 pages{1};
  std::int64_t firstPage = 0;  // into the field's page tables

  std::int64_t pageIndex(const Index3& page) const {
    return firstPage + page.x + pages.x * (page.y + pages.y * page.z);
  }
};

// The page-aligned part of a lattice of `dims` points that samples at points [lo, hi] can
// read: its first point `origin` and its point count (what an MPI rank holds of a field).
struct LatticeWindow {
  Index3 origin{0}, dims{2};
};
LatticeWindow latticeWindow(const Index3& dims, const Index3& lo, const Index3& hi);
// The whole lattice `geometry` as a window of itself, and a window's own lattice in world space.
inline LatticeWindow wholeLattice(const Geometry& geometry) { return {Index3(0), geometry.dims}; }
inline Geometry windowGeometry(const Geometry& geometry, const LatticeWindow& window) {
  return regionGeometry(geometry, window.origin, window.origin + window.dims - Index3(1));
}

// What a loader tells the builder about one level: which pages hold explicit values (VDB
// leaves, AMR boxes), the value of every other page, and any point's value.
struct LevelSource {
  Index3 dims{2};
  glm::dvec3 scale{1.0}, offset{0.0};
  std::function<bool(const Index3& page)> explicitPage;
  std::function<float(const Index3& page)> constant;
  std::function<float(const Index3& point)> value;
};

// A level source on the global lattice as seen from `window`: its pages and points shifted by
// the window's origin, so a loader builds a rank's window without the whole lattice.
LevelSource windowOf(LevelSource source, const LatticeWindow& window);

class SparseField {
 public:
  // geometry: the global lattice (levels give the values, the background in their constant pages).
  explicit SparseField(const Geometry& geometry);

  // Appends a level (coarsest first). A page becomes a brick when it or a high neighbour is
  // explicit or the two differ; all others stay constant, so memory follows the active pages.
  void addLevel(const LevelSource& source);

  const Geometry& geometry() const { return geometry_; }
  const std::vector<SparseLevel>& levels() const { return levels_; }
  const std::vector<std::int32_t>& pageBrick() const { return pageBrick_; }  // -1: constant
  const std::vector<float>& pageValue() const { return pageValue_; }         // constant pages
  const std::vector<float>& bricks() const { return bricks_; }
  std::int64_t brickCount() const { return static_cast<std::int64_t>(bricks_.size()) / kBrickVoxels; }
  std::int64_t pageCount() const { return static_cast<std::int64_t>(pageBrick_.size()); }
  std::size_t byteSize() const;

  // The interpolated value at global index position p: the finest level whose trilinear
  // stencil has data there (a NaN corner falls back to the next coarser level), NaN if none.
  template <class Real>
  Real sample(const glm::tvec3<Real>& p) const;
  // The stored value at a global lattice point (interpolated on coarser AMR levels).
  double pointValue(const Index3& point) const;

  // Per page of the global lattice, the range of every value its samples can read, padded by
  // a point as dense macro-cells are (backends skip pages the transfer function hides).
  void pageRanges(std::vector<float>& min, std::vector<float>& max, Index3& grid) const;

  // Per page of the global lattice, 1 where the finest level has a constant there (a VDB tile
  // or background), 0 where a brick: how skipped pages are counted. Empty when the finest
  // level is not on the global lattice.
  std::vector<std::uint8_t> tilePages() const;

  // The window of the field that samples at global points [lo, hi] can read: its own
  // lattice starts at global point `origin` (page-aligned) and its page tables and bricks
  // cover only that window, pages in it that are never sampled being constant NaN. MPI ranks
  // keep their block's window, so their memory follows the block, not the whole field.
  SparseField restrictedTo(const Index3& lo, const Index3& hi, Index3& origin) const;

 private:
  template <class Real>
  Real sampleLevel(const SparseLevel& level, const glm::tvec3<Real>& p) const;
  void exactPageRanges(std::vector<float>& min, std::vector<float>& max) const;

  Geometry geometry_;
  std::vector<SparseLevel> levels_;
  std::vector<std::int32_t> pageBrick_;
  std::vector<float> pageValue_;
  std::vector<float> bricks_;
};

template <class Real>
Real SparseField::sampleLevel(const SparseLevel& level, const glm::tvec3<Real>& p) const {
  int local[3];
  Real f[3];
  Index3 page;
  for (int a = 0; a < 3; ++a) {
    // The dense samplers' rule: base index clamped to [0, n - 2], fraction from it.
    const Real last = static_cast<Real>(level.dims[a] - 1);
    const Real q =
        std::clamp(p[a] * static_cast<Real>(level.scale[a]) + static_cast<Real>(level.offset[a]), Real(0), last);
    const auto i = std::min(static_cast<std::int64_t>(q), level.dims[a] - 2);
    f[a] = q - static_cast<Real>(i);
    page[a] = i / kPageCells;
    local[a] = static_cast<int>(i % kPageCells);
  }
  const std::int64_t index = level.pageIndex(page);
  const std::int32_t brick = pageBrick_[static_cast<std::size_t>(index)];
  if (brick < 0) return static_cast<Real>(pageValue_[static_cast<std::size_t>(index)]);
  const float* v = bricks_.data() + static_cast<std::size_t>(brick) * kBrickVoxels +
                   (local[0] + kBrickSide * (local[1] + kBrickSide * local[2]));
  constexpr int dy = kBrickSide, dz = kBrickSide * kBrickSide;
  auto at = [v](int offset) { return static_cast<Real>(v[offset]); };
  const Real c00 = at(0) + f[0] * (at(1) - at(0));
  const Real c10 = at(dy) + f[0] * (at(dy + 1) - at(dy));
  const Real c01 = at(dz) + f[0] * (at(dz + 1) - at(dz));
  const Real c11 = at(dz + dy) + f[0] * (at(dz + dy + 1) - at(dz + dy));
  const Real c0 = c00 + f[1] * (c10 - c00);
  const Real c1 = c01 + f[1] * (c11 - c01);
  return c0 + f[2] * (c1 - c0);
}

template <class Real>
Real SparseField::sample(const glm::tvec3<Real>& p) const {
  for (auto level = levels_.rbegin(); level != levels_.rend(); ++level) {
    const Real v = sampleLevel(*level, p);
    if (!std::isnan(v)) return v;
  }
  return std::numeric_limits<Real>::quiet_NaN();
}

// The sparse form of a dense volume: pages whose points are all equal become constant.
SparseField sparsify(const Volume& volume);
// Every point of the field's global lattice (the finest level, for AMR), as float32.
Volume densify(const SparseField& field);
// A sparse volume (or block of one) as dense float32 voxels; a dense volume as it is.
Volume densify(const Volume& volume);

}  // namespace vl3
