// Building sparse levels from what loaders know, their value ranges for empty-space
// skipping, a rank's share of them, and conversion from and to dense volumes.
#include "vl3/sparse_field.hpp"

#include <algorithm>
#include <limits>

#include "vl3/error.hpp"

namespace vl3 {
namespace {

bool sameValue(float a, float b) { return a == b || (std::isnan(a) && std::isnan(b)); }

Index3 pageGridOf(const Index3& dims) {
  Index3 pages;
  for (int a = 0; a < 3; ++a) pages[a] = (dims[a] - 1 + kPageCells - 1) / kPageCells;
  return pages;
}

template <class Body>
void forEachIndex(const Index3& extent, const Body& body) {
  for (std::int64_t z = 0; z < extent.z; ++z)
    for (std::int64_t y = 0; y < extent.y; ++y)
      for (std::int64_t x = 0; x < extent.x; ++x) body(Index3(x, y, z));
}

// The global points a level page's samples can read, [lo, hi] inclusive, one point wider.
void globalSupport(const SparseLevel& level, const Index3& page, glm::dvec3& lo, glm::dvec3& hi) {
  for (int a = 0; a < 3; ++a) {
    const double q0 = static_cast<double>(page[a] * kPageCells);
    const double q1 = q0 + kPageCells;
    const double g0 = (q0 - level.offset[a]) / level.scale[a];
    const double g1 = (q1 - level.offset[a]) / level.scale[a];
    lo[a] = std::min(g0, g1) - 1.0;
    hi[a] = std::max(g0, g1) + 1.0;
    // The first and last pages also serve the clamped positions beyond the level's lattice.
    if (page[a] == 0) lo[a] = -std::numeric_limits<double>::infinity();
    if (page[a] == level.pages[a] - 1) hi[a] = std::numeric_limits<double>::infinity();
  }
}

}  // namespace

SparseField::SparseField(const Geometry& geometry) : geometry_(geometry) {
  checkedVoxelCount(geometry.dims, "sparse volume");
  for (int a = 0; a < 3; ++a)
    if (geometry.dims[a] < 2)
      fail("sparse volume", std::string("axis ") + "xyz"[a] + " has one point; sparse grids need two or more");
}

void SparseField::addLevel(const LevelSource& source) {
  for (int a = 0; a < 3; ++a)
    if (source.dims[a] < 2)
      fail("sparse volume", "level " + std::to_string(levels_.size()) + " has one point on axis " + "xyz"[a]);
  SparseLevel level;
  level.dims = source.dims;
  level.scale = source.scale;
  level.offset = source.offset;
  level.pages = pageGridOf(source.dims);
  level.firstPage = pageCount();
  const auto count = static_cast<std::size_t>(level.pages.x * level.pages.y * level.pages.z);
  std::vector<std::uint8_t> isExplicit(count);
  std::vector<float> constant(count, 0.0f);
  auto local = [&](const Index3& page) {
    return static_cast<std::size_t>(page.x + level.pages.x * (page.y + level.pages.y * page.z));
  };
  forEachIndex(level.pages, [&](const Index3& page) {
    isExplicit[local(page)] = source.explicitPage(page) ? 1 : 0;
    if (!isExplicit[local(page)]) constant[local(page)] = source.constant(page);
  });
  pageBrick_.resize(pageBrick_.size() + count, -1);
  pageValue_.resize(pageValue_.size() + count, 0.0f);
  std::vector<std::uint8_t> needsBrick(count);
  std::size_t bricksNeeded = 0;
  forEachIndex(level.pages, [&](const Index3& page) {
    const std::size_t own = local(page);
    bool needs = isExplicit[own] != 0;
    for (int n = 1; n < 8 && !needs; ++n) {
      const Index3 next = page + Index3(n & 1, (n >> 1) & 1, (n >> 2) & 1);
      if (next.x >= level.pages.x || next.y >= level.pages.y || next.z >= level.pages.z) continue;
      needs = isExplicit[local(next)] || !sameValue(constant[local(next)], constant[own]);
    }
    needsBrick[own] = needs ? 1 : 0;
    bricksNeeded += needs ? 1 : 0;
  });
  bricks_.reserve(bricks_.size() + bricksNeeded * kBrickVoxels);  // no growth by doubling
  forEachIndex(level.pages, [&](const Index3& page) {
    const std::size_t own = local(page);
    const auto index = static_cast<std::size_t>(level.firstPage) + own;
    if (!needsBrick[own]) {
      pageValue_[index] = constant[own];
      return;
    }
    pageBrick_[index] = static_cast<std::int32_t>(brickCount());
    const std::size_t start = bricks_.size();
    bricks_.resize(start + kBrickVoxels);
    float* brick = bricks_.data() + start;
    forEachIndex(Index3(kBrickSide), [&](const Index3& l) {
      const Index3 point = glm::min(page * Index3(kPageCells) + l, level.dims - Index3(1));
      brick[l.x + kBrickSide * (l.y + kBrickSide * l.z)] = source.value(point);
    });
  });
  levels_.push_back(level);
}

double SparseField::pointValue(const Index3& point) const {
  for (auto level = levels_.rbegin(); level != levels_.rend(); ++level) {
    const glm::dvec3 q = glm::dvec3(point) * level->scale + level->offset;
    double v = 0.0;
    if (q == glm::floor(q) && glm::all(glm::greaterThanEqual(q, glm::dvec3(0.0))) &&
        glm::all(glm::lessThan(q, glm::dvec3(level->dims)))) {
      const Index3 at(q);
      const Index3 page = glm::min(at / Index3(kPageCells), level->pages - Index3(1));
      const Index3 local = at - page * Index3(kPageCells);
      const auto index = static_cast<std::size_t>(level->pageIndex(page));
      const std::int32_t brick = pageBrick_[index];
      v = brick < 0 ? pageValue_[index]
                    : bricks_[static_cast<std::size_t>(brick) * kBrickVoxels +
                              static_cast<std::size_t>(local.x + kBrickSide * (local.y + kBrickSide * local.z))];
    } else {
      v = sampleLevel(*level, glm::dvec3(point));
    }
    if (!std::isnan(v)) return v;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

std::size_t SparseField::byteSize() const {
  return pageBrick_.size() * sizeof(std::int32_t) + pageValue_.size() * sizeof(float) + bricks_.size() * sizeof(float);
}

// One level on the global lattice: each page's range over the points [8c - 1, 8c + 9] (its
// brick and a point either side, as dense macro-cells pad), read from the neighbours' bricks.
void SparseField::exactPageRanges(std::vector<float>& min, std::vector<float>& max) const {
  const SparseLevel& level = levels_.front();
  auto pageAt = [&](const Index3& page) { return static_cast<std::size_t>(level.pageIndex(page)); };
  forEachIndex(level.pages, [&](const Index3& page) {
    const std::size_t index = pageAt(page);
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    auto include = [&](float v) {
      if (!std::isfinite(v)) return;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    };
    for (int n = 0; n < 27; ++n) {
      const Index3 offset(n % 3 - 1, (n / 3) % 3 - 1, n / 9 - 1);
      const Index3 next = page + offset;
      if (glm::any(glm::lessThan(next, Index3(0))) || glm::any(glm::greaterThanEqual(next, level.pages))) continue;
      const std::size_t other = pageAt(next);
      const std::int32_t brick = pageBrick_[other];
      if (brick < 0) {
        include(pageValue_[other]);
        continue;
      }
      // The neighbour's points within [8c - 1, 8c + 9]: its last layer, all, or its first two.
      Index3 first, last;
      for (int a = 0; a < 3; ++a) {
        first[a] = offset[a] < 0 ? kPageCells - 1 : 0;
        last[a] = offset[a] < 0 ? kPageCells - 1 : (offset[a] == 0 ? kPageCells : 1);
      }
      const float* values = bricks_.data() + static_cast<std::size_t>(brick) * kBrickVoxels;
      for (std::int64_t z = first.z; z <= last.z; ++z)
        for (std::int64_t y = first.y; y <= last.y; ++y)
          for (std::int64_t x = first.x; x <= last.x; ++x) include(values[x + kBrickSide * (y + kBrickSide * z)]);
    }
    min[index] = lo;
    max[index] = hi;
  });
}

void SparseField::pageRanges(std::vector<float>& min, std::vector<float>& max, Index3& grid) const {
  grid = pageGridOf(geometry_.dims);
  const auto count = static_cast<std::size_t>(grid.x * grid.y * grid.z);
  min.assign(count, std::numeric_limits<float>::infinity());
  max.assign(count, -std::numeric_limits<float>::infinity());
  const SparseLevel& only = levels_.front();
  if (levels_.size() == 1 && only.scale == glm::dvec3(1.0) && only.offset == glm::dvec3(0.0) && only.pages == grid)
    return exactPageRanges(min, max);
  // Levels on other lattices (AMR): each page's whole range, spread to the global pages its
  // support overlaps, padded by a point.
  for (const SparseLevel& level : levels_)
    forEachIndex(level.pages, [&](const Index3& page) {
      const auto index = static_cast<std::size_t>(level.pageIndex(page));
      float lo = std::numeric_limits<float>::infinity(), hi = -lo;
      const std::int32_t brick = pageBrick_[index];
      const float* values = brick < 0 ? &pageValue_[index] : bricks_.data() + std::size_t(brick) * kBrickVoxels;
      for (int i = 0; i < (brick < 0 ? 1 : kBrickVoxels); ++i)
        if (std::isfinite(values[i])) {
          lo = std::min(lo, values[i]);
          hi = std::max(hi, values[i]);
        }
      if (lo > hi) return;
      glm::dvec3 supportLo, supportHi;
      globalSupport(level, page, supportLo, supportHi);
      Index3 first, last;
      for (int a = 0; a < 3; ++a) {
        const double g0 = std::max(supportLo[a], 0.0), g1 = std::min(supportHi[a], double(geometry_.dims[a] - 1));
        first[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(g0 / kPageCells)), 0, grid[a] - 1);
        last[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(g1 / kPageCells)), 0, grid[a] - 1);
      }
      for (std::int64_t z = first.z; z <= last.z; ++z)
        for (std::int64_t y = first.y; y <= last.y; ++y)
          for (std::int64_t x = first.x; x <= last.x; ++x) {
            const auto cell = static_cast<std::size_t>(x + grid.x * (y + grid.y * z));
            min[cell] = std::min(min[cell], lo);
            max[cell] = std::max(max[cell], hi);
          }
    });
}

std::vector<std::uint8_t> SparseField::tilePages() const {
  const SparseLevel& finest = levels_.back();
  if (finest.pages != pageGridOf(geometry_.dims)) return {};
  const auto count = static_cast<std::size_t>(finest.pages.x * finest.pages.y * finest.pages.z);
  std::vector<std::uint8_t> tiles(count);
  for (std::size_t i = 0; i < count; ++i) tiles[i] = pageBrick_[static_cast<std::size_t>(finest.firstPage) + i] < 0;
  return tiles;
}

namespace {

// Whether a page's support [supportLo, supportHi] meets global points [lo, hi] on axis a.
bool supportMeets(const glm::dvec3& supportLo, const glm::dvec3& supportHi, const Index3& lo, const Index3& hi, int a) {
  return supportHi[a] >= static_cast<double>(lo[a]) && supportLo[a] <= static_cast<double>(hi[a]);
}

// Whether samples at global points [lo, hi] can read the level's page.
bool pageServes(const SparseLevel& level, const Index3& page, const Index3& lo, const Index3& hi) {
  glm::dvec3 supportLo, supportHi;
  globalSupport(level, page, supportLo, supportHi);
  return supportMeets(supportLo, supportHi, lo, hi, 0) && supportMeets(supportLo, supportHi, lo, hi, 1) &&
         supportMeets(supportLo, supportHi, lo, hi, 2);
}

// The box of the level's pages that samples at global points [lo, hi] can read, axis by axis
// (a page's support is a box); page 0 alone when none can (the window then holds one NaN page).
void servingPages(const SparseLevel& level, const Index3& lo, const Index3& hi, Index3& first, Index3& last) {
  bool none = false;
  for (int a = 0; a < 3; ++a) {
    first[a] = level.pages[a];
    last[a] = -1;
    for (std::int64_t p = 0; p < level.pages[a]; ++p) {
      glm::dvec3 supportLo, supportHi;
      globalSupport(level, Index3(p), supportLo, supportHi);
      if (!supportMeets(supportLo, supportHi, lo, hi, a)) continue;
      first[a] = std::min(first[a], p);
      last[a] = p;
    }
    none = none || last[a] < 0;
  }
  if (none) first = last = Index3(0);
}

}  // namespace

LatticeWindow latticeWindow(const Index3& dims, const Index3& lo, const Index3& hi) {
  // The pages a level on the lattice would keep, so that the finest level (on it) keeps its
  // offset 0 in the window and the backends their fast paths.
  SparseLevel lattice;
  lattice.dims = dims;
  lattice.pages = pageGridOf(dims);
  Index3 first, last;
  servingPages(lattice, lo, hi, first, last);
  LatticeWindow window;
  window.origin = first * Index3(kPageCells);
  window.dims = glm::min(dims, (last + Index3(1)) * Index3(kPageCells) + Index3(1)) - window.origin;
  return window;
}

LevelSource windowOf(LevelSource source, const LatticeWindow& window) {
  const Index3 origin = window.origin, firstPage = window.origin / Index3(kPageCells);
  source.dims = window.dims;
  source.explicitPage = [explicitPage = std::move(source.explicitPage), firstPage](const Index3& page) {
    return explicitPage(page + firstPage);
  };
  source.constant = [constant = std::move(source.constant), firstPage](const Index3& page) {
    return constant(page + firstPage);
  };
  source.value = [value = std::move(source.value), origin](const Index3& point) { return value(point + origin); };
  return source;
}

SparseField SparseField::restrictedTo(const Index3& lo, const Index3& hi, Index3& origin) const {
  const LatticeWindow lattice = latticeWindow(geometry_.dims, lo, hi);
  origin = lattice.origin;
  SparseField part(windowGeometry(geometry_, lattice));
  for (const SparseLevel& level : levels_) {
    Index3 first, last;
    servingPages(level, lo, hi, first, last);
    SparseLevel window = level;
    const Index3 levelOrigin = first * Index3(kPageCells);
    window.dims = glm::min(level.dims, (last + Index3(1)) * Index3(kPageCells) + Index3(1)) - levelOrigin;
    window.pages = pageGridOf(window.dims);
    // Window point q' = q - levelOrigin for level point q = (g' + origin) scale + offset.
    window.offset = level.offset + glm::dvec3(origin) * level.scale - glm::dvec3(levelOrigin);
    window.firstPage = part.pageCount();
    part.pageBrick_.resize(
        part.pageBrick_.size() + static_cast<std::size_t>(window.pages.x * window.pages.y * window.pages.z), -1);
    part.pageValue_.resize(part.pageBrick_.size(), std::numeric_limits<float>::quiet_NaN());
    forEachIndex(window.pages, [&](const Index3& local) {
      const Index3 page = first + local;
      if (!pageServes(level, page, lo, hi)) return;  // never sampled: NaN
      const auto from = static_cast<std::size_t>(level.pageIndex(page));
      const auto to = static_cast<std::size_t>(window.pageIndex(local));
      const std::int32_t brick = pageBrick_[from];
      if (brick < 0) {
        part.pageValue_[to] = pageValue_[from];
        return;
      }
      part.pageBrick_[to] = static_cast<std::int32_t>(part.brickCount());
      const auto values = bricks_.begin() + static_cast<std::ptrdiff_t>(brick) * kBrickVoxels;
      part.bricks_.insert(part.bricks_.end(), values, values + kBrickVoxels);
    });
    part.levels_.push_back(window);
  }
  return part;
}

SparseField sparsify(const Volume& volume) {
  SparseField field(volume.geometry());
  LevelSource source;
  source.dims = volume.dims();
  auto pageLast = [&](const Index3& page) {
    return glm::min(page * Index3(kPageCells) + Index3(kPageCells - 1), volume.dims() - Index3(1));
  };
  source.explicitPage = [&](const Index3& page) {
    const Index3 first = page * Index3(kPageCells), last = pageLast(page);
    const auto v0 = static_cast<float>(volume.value(first.x, first.y, first.z));
    for (std::int64_t z = first.z; z <= last.z; ++z)
      for (std::int64_t y = first.y; y <= last.y; ++y)
        for (std::int64_t x = first.x; x <= last.x; ++x)
          if (!sameValue(static_cast<float>(volume.value(x, y, z)), v0)) return true;
    return false;
  };
  source.constant = [&](const Index3& page) {
    const Index3 first = page * Index3(kPageCells);
    return static_cast<float>(volume.value(first.x, first.y, first.z));
  };
  source.value = [&](const Index3& p) { return static_cast<float>(volume.value(p.x, p.y, p.z)); };
  field.addLevel(source);
  return field;
}

Volume densify(const SparseField& field) {
  Volume dense(field.geometry(), VoxelType::Float32);
  float* out = dense.mutableVoxels<float>();
  forEachIndex(field.geometry().dims, [&](const Index3& p) {
    out[dense.linearIndex(p.x, p.y, p.z)] = static_cast<float>(field.pointValue(p));
  });
  return dense;
}

Volume densify(const Volume& volume) {
  if (!volume.sparse()) return volume;
  Volume dense(volume.geometry(), VoxelType::Float32);
  float* out = dense.mutableVoxels<float>();
  forEachIndex(volume.dims(), [&](const Index3& p) {
    out[dense.linearIndex(p.x, p.y, p.z)] = static_cast<float>(volume.value(p.x, p.y, p.z));
  });
  return dense;
}

}  // namespace vl3
