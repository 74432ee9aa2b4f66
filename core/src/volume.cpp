// Dense volume storage, checked sizes (64-bit throughout), value range and histogram.
// Non-finite voxels are excluded from ranges: they render as transparent.
#include "vl3/volume.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "vl3/error.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {

double Geometry::minSpacing() const { return std::min({spacing.x, spacing.y, spacing.z}); }

void reverseAxis(Volume& volume, int axis) {
  const Index3 d = volume.dims();
  const std::size_t size = voxelSize(volume.type());
  std::byte* data = volume.mutableBytes();
  for (std::int64_t z = 0; z < (axis == 2 ? d.z / 2 : d.z); ++z)
    for (std::int64_t y = 0; y < (axis == 1 ? d.y / 2 : d.y); ++y)
      for (std::int64_t x = 0; x < (axis == 0 ? d.x / 2 : d.x); ++x) {
        const Index3 p(x, y, z);
        Index3 q = p;
        q[axis] = d[axis] - 1 - p[axis];
        std::swap_ranges(data + volume.linearIndex(p.x, p.y, p.z) * static_cast<std::int64_t>(size),
                         data + (volume.linearIndex(p.x, p.y, p.z) + 1) * static_cast<std::int64_t>(size),
                         data + volume.linearIndex(q.x, q.y, q.z) * static_cast<std::int64_t>(size));
      }
  Geometry& g = volume.geometry();
  g.origin[axis] -= static_cast<double>(d[axis] - 1) * g.spacing[axis];
}

Geometry regionGeometry(const Geometry& whole, const Index3& lo, const Index3& hi) {
  Geometry region = whole;
  region.dims = hi - lo + Index3(1);
  region.origin = whole.origin + glm::dvec3(lo) * whole.spacing;
  return region;
}

Geometry cellCentredGeometry(const Geometry& points) {
  Geometry cells = points;
  for (int a = 0; a < 3; ++a)
    if (cells.dims[a] > 1) {
      cells.dims[a] -= 1;
      cells.origin[a] += 0.5 * cells.spacing[a];
    }
  return cells;
}

std::int64_t checkedVoxelCount(const Index3& dims, std::string_view where) {
  const std::string place(where);
  for (int a = 0; a < 3; ++a)
    if (dims[a] <= 0)
      fail(place, "dimension " + std::string(1, "xyz"[a]) + " is " + std::to_string(dims[a]) +
                      "; every dimension must be at least 1");
  std::int64_t count = 1;
  for (int a = 0; a < 3; ++a) {
    if (__builtin_mul_overflow(count, dims[a], &count))
      fail(place, "dimensions " + std::to_string(dims.x) + " x " + std::to_string(dims.y) + " x " +
                      std::to_string(dims.z) + " overflow a 64-bit voxel count");
  }
  return count;
}

std::int64_t checkedByteCount(const Index3& dims, VoxelType type, std::string_view where) {
  std::int64_t bytes = 0;
  if (__builtin_mul_overflow(checkedVoxelCount(dims, where), static_cast<std::int64_t>(voxelSize(type)), &bytes))
    fail(std::string(where), "volume size in bytes overflows 64 bits");
  return bytes;
}

Volume::Volume(const Geometry& geometry, VoxelType type) : geometry_(geometry), type_(type) {
  const auto bytes = checkedByteCount(geometry.dims, type, "volume");
  bytes_ = std::make_shared<std::vector<std::byte>>(static_cast<std::size_t>(bytes));
}

Volume::Volume(const Geometry& geometry, VoxelType type, std::shared_ptr<std::vector<std::byte>> bytes)
    : geometry_(geometry), type_(type), bytes_(std::move(bytes)) {
  const auto expected = checkedByteCount(geometry.dims, type, "volume");
  if (!bytes_ || static_cast<std::int64_t>(bytes_->size()) != expected)
    fail("volume", "storage holds " + std::to_string(bytes_ ? bytes_->size() : 0) + " bytes, expected " +
                       std::to_string(expected));
}

Volume::Volume(const Geometry& geometry, std::shared_ptr<const SparseField> field, const Index3& offset)
    : geometry_(geometry), type_(VoxelType::Float32), sparse_(std::move(field)), sparseOffset_(offset) {
  checkedVoxelCount(geometry.dims, "sparse volume");
  const Index3 end = offset + geometry.dims;
  for (int a = 0; a < 3; ++a)
    if (offset[a] < 0 || end[a] > sparse_->geometry().dims[a])
      fail("sparse volume", "a block reaches outside its field on axis " + std::string(1, "xyz"[a]));
}

std::vector<std::byte>& Volume::denseBytes() const {
  if (sparse_) fail("volume", "a sparse volume has no dense voxels (this path needs densify() first)");
  if (!bytes_) fail("volume", "no voxels loaded");
  return *bytes_;
}

std::size_t Volume::storageBytes() const { return sparse_ ? sparse_->byteSize() : byteSize(); }

double Volume::value(std::int64_t x, std::int64_t y, std::int64_t z) const {
  if (sparse_) return sparse_->pointValue(sparseOffset_ + Index3(x, y, z));
  const auto index = linearIndex(x, y, z);
  return dispatchVoxelType(type_, [&](auto tag) {
    using T = typename decltype(tag)::type;
    return static_cast<double>(voxels<T>()[index]);
  });
}

void Volume::setValue(std::int64_t x, std::int64_t y, std::int64_t z, double v) {
  if (sparse_) fail("volume", "a sparse volume is read-only");
  const auto index = linearIndex(x, y, z);
  dispatchVoxelType(type_, [&](auto tag) {
    using T = typename decltype(tag)::type;
    mutableVoxels<T>()[index] = static_cast<T>(v);
  });
}

namespace {

// Calls visit(value, points it stands for) over every level's own points: a constant page
// once for all of them, a brick per point (its shared high faces belong to the next page).
template <class Visit>
void visitSparseValues(const SparseField& field, const Visit& visit) {
  for (const SparseLevel& level : field.levels())
    for (std::int64_t pz = 0; pz < level.pages.z; ++pz)
      for (std::int64_t py = 0; py < level.pages.y; ++py)
        for (std::int64_t px = 0; px < level.pages.x; ++px) {
          const Index3 page(px, py, pz);
          Index3 own;  // the last page also owns the level's last point
          for (int a = 0; a < 3; ++a)
            own[a] = page[a] + 1 < level.pages[a] ? kPageCells : level.dims[a] - page[a] * kPageCells;
          const auto index = static_cast<std::size_t>(level.pageIndex(page));
          const std::int32_t brick = field.pageBrick()[index];
          if (brick < 0) {
            visit(static_cast<double>(field.pageValue()[index]), own.x * own.y * own.z);
            continue;
          }
          const float* values = field.bricks().data() + static_cast<std::size_t>(brick) * kBrickVoxels;
          for (std::int64_t z = 0; z < own.z; ++z)
            for (std::int64_t y = 0; y < own.y; ++y)
              for (std::int64_t x = 0; x < own.x; ++x)
                visit(static_cast<double>(values[x + kBrickSide * (y + kBrickSide * z)]), std::int64_t{1});
        }
}

ValueRange sparseRange(const Volume& volume) {
  ValueRange range;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  visitSparseValues(*volume.sparse(), [&](double v, std::int64_t) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  });
  range.finiteCount = volume.voxelCount();
  if (lo <= hi) {
    range.min = lo;
    range.max = hi;
  }
  return range;
}

}  // namespace

ValueRange computeRange(const Volume& volume) {
  if (volume.sparse()) return sparseRange(volume);
  return dispatchVoxelType(volume.type(), [&](auto tag) {
    using T = typename decltype(tag)::type;
    const T* data = volume.voxels<T>();
    const std::int64_t n = volume.voxelCount();
    ValueRange range;
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    for (std::int64_t i = 0; i < n; ++i) {
      const auto v = static_cast<double>(data[i]);
      if constexpr (isFloatVoxel<T>) {
        if (!std::isfinite(v)) {
          ++range.nonFiniteCount;
          continue;
        }
      }
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    range.finiteCount = n - range.nonFiniteCount;
    if (range.finiteCount > 0) {
      range.min = lo;
      range.max = hi;
    }
    return range;
  });
}

Histogram computeHistogram(const Volume& volume, const ValueRange& range, int bins) {
  Histogram histogram{range.min, range.max, std::vector<std::int64_t>(static_cast<std::size_t>(bins), 0)};
  const double width = range.max - range.min;
  auto binOf = [&](double v) {
    return std::clamp(width > 0 ? static_cast<int>((v - range.min) / width * bins) : 0, 0, bins - 1);
  };
  if (volume.sparse()) {
    visitSparseValues(*volume.sparse(), [&](double v, std::int64_t count) {
      if (std::isfinite(v)) histogram.counts[static_cast<std::size_t>(binOf(v))] += count;
    });
    return histogram;
  }
  dispatchVoxelType(volume.type(), [&](auto tag) {
    using T = typename decltype(tag)::type;
    const T* data = volume.voxels<T>();
    for (std::int64_t i = 0; i < volume.voxelCount(); ++i) {
      const auto v = static_cast<double>(data[i]);
      if (!std::isfinite(v)) continue;
      ++histogram.counts[static_cast<std::size_t>(binOf(v))];
    }
  });
  return histogram;
}

Volume convertVoxels(const Volume& voxels, VoxelType type) {
  if (voxels.type() == type) return voxels;
  Volume out(voxels.geometry(), type);
  dispatchVoxelType(voxels.type(), [&](auto from) {
    using From = typename decltype(from)::type;
    dispatchVoxelType(type, [&](auto to) {
      using To = typename decltype(to)::type;
      const From* in = voxels.voxels<From>();
      To* result = out.mutableVoxels<To>();
      for (std::int64_t i = 0; i < voxels.voxelCount(); ++i) result[i] = static_cast<To>(in[i]);
    });
  });
  return out;
}

}  // namespace vl3
