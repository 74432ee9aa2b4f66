// The host's side of device/layout.h: filling the shared structs from a frame's camera,
// table, brick and sparse field, once for every device backend.
#pragma once
#include <algorithm>
#include <string>
#include <type_traits>

#include "vl3/camera.hpp"
#include "vl3/render/bricks.hpp"
#include "vl3/render/device/layout.h"
#include "vl3/render/transfer_function.hpp"
#include "vl3/renderer.hpp"
#include "vl3/sparse_field.hpp"
#include "vl3/volume.hpp"

namespace vl3::device {

// The camera, the lattice and the brick's owned box, in the precision of `setup`'s fields
// (the ray-setup fields of Vl3RaySetup<Real> or Vl3GlFrame).
template <class Setup>
void fillRaySetup(Setup& s, const Camera& camera, const RayBasis& basis, const Geometry& global, double dt,
                  const Brick& brick) {
  using Real = std::remove_reference_t<decltype(s.dt)>;
  for (int a = 0; a < 3; ++a) {
    s.eye[a] = static_cast<Real>(camera.eye[a]);
    s.forward[a] = static_cast<Real>(basis.forward[a]);
    s.right[a] = static_cast<Real>(basis.right[a]);
    s.up[a] = static_cast<Real>(basis.up[a]);
    s.gridOrigin[a] = static_cast<Real>(global.origin[a]);
    s.spacing[a] = static_cast<Real>(global.spacing[a]);
    s.boxLo[a] = static_cast<Real>(brick.box.lo[a]);
    s.boxHi[a] = static_cast<Real>(brick.box.hi[a]);
    s.dataLo[a] = static_cast<Real>(brick.dataLo[a]);
  }
  s.halfWidth = static_cast<Real>(basis.halfWidth);
  s.halfHeight = static_cast<Real>(basis.halfHeight);
  s.dt = static_cast<Real>(dt);
  s.tNear = static_cast<Real>(camera.nearDistance);
}

// The frame fields common to every brick (Vl3Frame or Vl3GlFrame): image size, projection,
// the table's placement (its last entry is padding), early termination, texel scale.
template <class Frame>
void fillFrame(Frame& f, const Camera& camera, const RenderParams& params, const SampleTable& table, int width,
               int height, float valueScale) {
  f.width = width;
  f.height = height;
  f.perspective = camera.projection == Projection::Perspective ? 1 : 0;
  f.tableLo = table.lo;
  f.tableScale = table.scale;
  f.tableLast = static_cast<float>(table.entries.size() - 2);
  f.minTransmittance = static_cast<float>(1.0 - std::min(params.earlyTermination, 1.0));
  f.valueScale = valueScale;
  f.valueOffset = 0.0f;
}

// The frame fields of one brick: which upper faces it owns, its stored voxels, its cells.
template <class Frame>
void fillBrick(Frame& f, const Brick& brick, const Index3& cellGrid) {
  for (int a = 0; a < 3; ++a) {
    f.closedHi[a] = brick.box.closedHi[a] ? 1 : 0;
    f.dims[a] = static_cast<int>(brick.dims[a]);
    f.cellGrid[a] = static_cast<int>(cellGrid[a]);
  }
}

// A sparse field's levels; fails naming `backend` beyond VL3_MAX_LEVELS.
Vl3Levels deviceLevels(const SparseField& field, const std::string& backend);

}  // namespace vl3::device
