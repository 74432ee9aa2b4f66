// Dense scalar volume: voxel values at grid points (VTK point-data convention),
// x fastest, with world spacing and origin. Storage is shared so blocks can alias it.
#pragma once
#include <cstddef>
#include <cstdint>
#include <glm/glm.hpp>
#include <memory>
#include <string>
#include <vector>

#include "vl3/voxel_type.hpp"

namespace vl3 {

using Index3 = glm::i64vec3;
class SparseField;

// World placement of a grid: voxel (i,j,k) sits at origin + (i,j,k) * spacing.
struct Geometry {
  Index3 dims{0, 0, 0};
  glm::dvec3 spacing{1.0, 1.0, 1.0};
  glm::dvec3 origin{0.0, 0.0, 0.0};

  glm::dvec3 worldMin() const { return origin; }
  glm::dvec3 worldMax() const { return origin + glm::dvec3(dims - Index3(1)) * spacing; }
  double minSpacing() const;
  std::int64_t linearIndex(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return x + dims.x * (y + dims.y * z);
  }
};

// Points [lo, hi] (inclusive) of a grid, placed where they sit in it.
Geometry regionGeometry(const Geometry& whole, const Index3& lo, const Index3& hi);

// Where cell data sits on a grid of points: one sample per cell, at its centre; an axis of one
// point (a flat image) keeps its single layer.
Geometry cellCentredGeometry(const Geometry& points);

// Multiplies dims by the voxel size, throwing vl3::Error (naming `where`) on
// non-positive dims or a product that does not fit in 64 bits.
std::int64_t checkedVoxelCount(const Index3& dims, std::string_view where);
std::int64_t checkedByteCount(const Index3& dims, VoxelType type, std::string_view where);

class Volume {
 public:
  Volume() = default;
  // Allocates zero-filled storage.
  Volume(const Geometry& geometry, VoxelType type);
  // Takes ownership of bytes, which must hold exactly dims.x*dims.y*dims.z voxels.
  Volume(const Geometry& geometry, VoxelType type, std::shared_ptr<std::vector<std::byte>> bytes);
  // A sparse volume (float32, no dense voxels): its voxel (0,0,0) is the field's global point
  // `offset` (a block's first stored voxel); blocks of one field share it.
  Volume(const Geometry& geometry, std::shared_ptr<const SparseField> field, const Index3& offset);

  const Geometry& geometry() const { return geometry_; }
  Geometry& geometry() { return geometry_; }
  const Index3& dims() const { return geometry_.dims; }
  VoxelType type() const { return type_; }
  std::int64_t voxelCount() const { return geometry_.dims.x * geometry_.dims.y * geometry_.dims.z; }
  std::size_t byteSize() const { return bytes_ ? bytes_->size() : 0; }
  bool empty() const { return !sparse_ && (!bytes_ || bytes_->empty()); }

  // Sparse volumes have no dense voxels: the accessors below refuse them with an error.
  const SparseField* sparse() const { return sparse_.get(); }
  const std::shared_ptr<const SparseField>& sparseShared() const { return sparse_; }
  const Index3& sparseOffset() const { return sparseOffset_; }
  // Bytes the voxels take in memory, dense or sparse.
  std::size_t storageBytes() const;

  const std::byte* bytes() const { return denseBytes().data(); }
  std::byte* mutableBytes() { return denseBytes().data(); }
  template <class T>
  const T* voxels() const {
    return reinterpret_cast<const T*>(denseBytes().data());
  }
  template <class T>
  T* mutableVoxels() {
    return reinterpret_cast<T*>(denseBytes().data());
  }

  std::int64_t linearIndex(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return geometry_.linearIndex(x, y, z);
  }
  // Slow, type-dispatched access for tests, tools and the reference path.
  double value(std::int64_t x, std::int64_t y, std::int64_t z) const;
  void setValue(std::int64_t x, std::int64_t y, std::int64_t z, double v);

 private:
  Geometry geometry_;
  VoxelType type_ = VoxelType::UInt8;
  std::vector<std::byte>& denseBytes() const;

  std::shared_ptr<std::vector<std::byte>> bytes_;
  std::shared_ptr<const SparseField> sparse_;
  Index3 sparseOffset_{0};
};

// Range over finite values; NaN and +-Inf voxels are counted, not ranged.
struct ValueRange {
  double min = 0.0;
  double max = 0.0;
  std::int64_t finiteCount = 0;
  std::int64_t nonFiniteCount = 0;
};
ValueRange computeRange(const Volume& volume);

struct Histogram {
  double min = 0.0;
  double max = 0.0;
  std::vector<std::int64_t> counts;
};
Histogram computeHistogram(const Volume& volume, const ValueRange& range, int bins);

// For a grid whose `axis` runs from its origin towards negative world coordinates (a flipped
// VTK Direction, a negative NRRD space direction): reorders the voxels so the axis runs
// forwards and moves the origin to the far end; every voxel keeps its world position.
void reverseAxis(Volume& volume, int axis);

// The voxels converted to `type` (static_cast per voxel); shares the storage when the
// type already matches. Device backends use it for the formats their devices take.
Volume convertVoxels(const Volume& voxels, VoxelType type);

}  // namespace vl3
