// Sort-last data decomposition: N equal blocks on a grid of splits, each owning a
// half-open box of the global sample space, with ghost voxels for interpolation.
#pragma once
#include <cstdint>
#include <vector>

#include "vl3/camera.hpp"
#include "vl3/volume.hpp"

namespace vl3 {

// Box in continuous global index space (voxel i at coordinate i). Upper faces are
// open except where the block touches the volume's upper face, so each sample
// position belongs to exactly one block.
struct OwnedBox {
  glm::dvec3 lo{0.0};
  glm::dvec3 hi{0.0};
  glm::bvec3 closedHi{true};

  bool contains(const glm::dvec3& p) const {
    for (int a = 0; a < 3; ++a) {
      if (!(p[a] >= lo[a])) return false;
      if (closedHi[a] ? !(p[a] <= hi[a]) : !(p[a] < hi[a])) return false;
    }
    return true;
  }
};

struct BlockExtent {
  int id = 0;
  Index3 gridCoord{0};
  Index3 ownedLo{0};  // first owned voxel plane per axis
  Index3 ownedHi{0};  // last owned voxel plane per axis (the box's upper face)
  Index3 dataLo{0};   // first stored voxel, ghost layers included
  Index3 dataHi{0};   // last stored voxel, ghost layers included
  glm::bvec3 lastOnAxis{true};

  OwnedBox ownedBox() const;
};

class Decomposition {
 public:
  // Splits dims into `blocks` blocks (any count >= 1) on a grid chosen to keep
  // blocks close to cubic; `ghost` extra voxel layers feed interpolation.
  Decomposition(const Index3& dims, int blocks, int ghost = 1);

  const std::vector<BlockExtent>& blocks() const { return blocks_; }
  const Index3& grid() const { return grid_; }
  const std::vector<std::int64_t>& splits(int axis) const { return splits_[axis]; }

  // Block ids front to back for this camera (exact for perspective and orthographic).
  std::vector<int> visibilityOrder(const Camera& camera, const Geometry& geometry) const;

 private:
  Index3 grid_{1};
  std::vector<std::int64_t> splits_[3];
  std::vector<BlockExtent> blocks_;
};

// A block as a renderer sees it: its voxels (ghosts included), where they sit in
// the global grid, and the global geometry that defines rays and the sample lattice.
struct Block {
  BlockExtent extent;
  Volume data;      // dims = dataHi - dataLo + 1, geometry placed in world space
  Geometry global;  // the whole volume's geometry

  // A sparse block: the global point of its field's lattice point 0 (a rank holds a window
  // of the whole field); backends sample the field relative to it, as dense data to dataLo.
  Index3 fieldOrigin() const { return extent.dataLo - data.sparseOffset(); }
};

// Copies one block out of a whole volume; a single block shares the volume's storage.
Block extractBlock(const Volume& volume, const Decomposition& decomposition, int id);

}  // namespace vl3
