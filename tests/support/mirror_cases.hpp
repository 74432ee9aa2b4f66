// Random inputs for the mirror tests (render/include/vl3/render/device/MIRRORS.md): the same
// cases go to a C++ original and to its OpenCL and GLSL copies, which must agree.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <string>
#include <vector>

#include "vl3/camera.hpp"
#include "vl3/decomposition.hpp"
#include "vl3/render/bricks.hpp"
#include "vl3/render/device/layout.hpp"
#include "vl3/render/effects.hpp"
#include "vl3/render/sampling.hpp"
#include "vl3/volume.hpp"

namespace vl3::test {

// A camera on an image, a global lattice, a step and one block's owned box: every pixel's
// ray is a case for ownedSpan and the jitter hash.
struct RayCase {
  Camera camera;
  Geometry global;
  int width = 0, height = 0;
  double dt = 1.0;
  Brick brick;  // dataLo and dims the box's voxels, box the owned samples
  LatticeRay ray(int px, int py) const;
};
std::vector<RayCase> randomRayCases(int count, std::uint32_t seed);
// The case's ray setup and frame fields as the kernels read them (Vl3RaySetup and Vl3Frame,
// or both in Vl3GlFrame); no table, which spans do not read.
template <class Setup, class Frame>
void fillDeviceCase(const RayCase& c, Setup& setup, Frame& frame) {
  const RayBasis basis = RayGenerator(c.camera, c.width, c.height).basis();
  device::fillRaySetup(setup, c.camera, basis, c.global, c.dt, c.brick);
  frame.width = c.width;
  frame.height = c.height;
  frame.perspective = c.camera.projection == Projection::Perspective ? 1 : 0;
  device::fillBrick(frame, c.brick, Index3(1));
}
// Checks a device's first and last owned sample and jitter fraction (seed `seed`) of every
// pixel of `c`, row-major, against ownedSpan and jitterFraction; the count of pixels that own
// samples (an empty span may be any last < first).
std::size_t expectRaysAsTheOriginal(const RayCase& c, std::uint32_t seed, const std::vector<std::int64_t>& first,
                                    const std::vector<std::int64_t>& last, const std::vector<double>& jitter);

// A start, step and sample count on a grid of macro-cells: a case for the cell walk.
struct WalkCase {
  glm::vec3 start{0.0f}, delta{0.0f};
  int count = 0;
  Index3 grid{1};
};
std::vector<WalkCase> randomWalkCases(int count, std::uint32_t seed);
// The walk's cells (x + grid.x (y + grid.y z)) and each cell's last sample (at least -1),
// interleaved, for `steps` steps of render's CellWalk.
std::vector<std::int32_t> walkSequence(const WalkCase& walk, int steps);

// A premultiplied colour, an index-space gradient and a unit direction to the eye, with the
// lights and shading constants of a random scene: a case for Blinn-Phong.
struct ShadeCase {
  glm::vec3 rgb{0.0f};
  float alpha = 0.0f;
  glm::vec3 gradient{0.0f}, toEye{0.0f, 0.0f, 1.0f};
};
std::vector<ShadeCase> randomShadeCases(int count, std::uint32_t seed);
// The cases as the mirror kernels read them: rgb, alpha, gradient, toEye (10 floats each).
std::vector<float> packShadeCases(const std::vector<ShadeCase>& cases);

// The scene the shading cases are lit in: three lights (one a headlight), a gradient
// threshold, unequal spacing.
struct ShadeScene {
  Effects effects;
  Geometry global{{20, 30, 40}, {0.7, 1.3, 2.1}, {0, 0, 0}};
  ShadeScene();
  device::Vl3Effects constants(const std::string& backend) const;
};
// Checks a device's lit colours (3 per case) against the C++ original within 1e-6, and that
// most cases were lit (so the comparison is not of unshaded colours only).
void expectShadedAsTheOriginal(const ShadeScene& scene, const std::vector<ShadeCase>& cases,
                               const std::vector<double>& lit);

}  // namespace vl3::test
