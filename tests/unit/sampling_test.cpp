// The global sample lattice: owned spans hold exactly the samples inside a box,
// and adjacent boxes neither share nor drop a sample.
#include "vl3/render/sampling.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "vl3/camera.hpp"
#include "vl3/decomposition.hpp"
#include "vl3/error.hpp"

namespace vl3 {
namespace {

TEST(Sampling, SpanMatchesBruteForceMembership) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-30.0, 60.0);
  const OwnedBox box{{0.0, 0.0, 0.0}, {20.0, 15.0, 10.0}, {false, true, false}};
  for (int trial = 0; trial < 300; ++trial) {
    const glm::dvec3 origin(u(rng), u(rng), u(rng));
    const glm::dvec3 target(u(rng) * 0.3 + 5, u(rng) * 0.2 + 5, u(rng) * 0.1 + 5);
    const Ray ray{origin, glm::normalize(target - origin)};
    LatticeRay lattice;
    lattice.origin = ray.origin;
    lattice.direction = ray.direction;
    lattice.dt = 0.37;
    const SampleSpan span = ownedSpan(lattice, box);
    for (std::int64_t k = 0; k < 600; ++k) {
      const bool inside = box.contains(samplePosition(lattice, k));
      EXPECT_EQ(inside, k >= span.first && k <= span.last) << "trial " << trial << " k " << k;
    }
  }
}

// Every pixel whose ray takes a sample in a block lies in the block's footprint, and the
// footprint is the tight rectangle of those pixels widened by at most three on each side
// (a pixel for rounding, one for the floor or ceiling, and one because the box reaches its
// extreme column or row at a corner, which may fall between pixel centres).
TEST(Sampling, BlockFootprintHoldsEveryPixelThatSamplesTheBlock) {
  Geometry geometry;
  geometry.dims = {41, 29, 23};
  geometry.spacing = {1.0, 1.3, 0.8};
  geometry.origin = {-7.0, 2.0, 5.0};
  const Decomposition d(geometry.dims, 8);
  const int width = 72, height = 48;
  int checked = 0;
  for (const Projection projection : {Projection::Perspective, Projection::Orthographic})
    for (const double azimuth : {0.0, 35.0, 130.0, 250.0})
      for (const double elevation : {-60.0, 10.0, 80.0}) {
        const Camera camera = orbitCamera(geometry, azimuth, elevation, double(width) / height, projection);
        const RayGenerator rays(camera, width, height);
        for (const auto& block : d.blocks()) {
          const OwnedBox box = block.ownedBox();
          const PixelRect rect =
              rays.footprint(geometry.origin + box.lo * geometry.spacing, geometry.origin + box.hi * geometry.spacing);
          PixelRect tight{width, height, 0, 0};
          for (int y = 0; y < height; ++y)
            for (int x = 0; x < width; ++x) {
              if (ownedSpan(toLattice(rays.ray(x, y), geometry, 0.3, 0.0), box).count() == 0) continue;
              EXPECT_TRUE(rect.contains(x, y)) << "pixel " << x << "," << y << " block " << block.id;
              tight = {std::min(tight.x0, x), std::min(tight.y0, y), std::max(tight.x1, x + 1),
                       std::max(tight.y1, y + 1)};
              ++checked;
            }
          if (tight.x0 >= tight.x1) continue;  // the block is off screen from here
          EXPECT_GE(rect.x0, tight.x0 - 3);
          EXPECT_GE(rect.y0, tight.y0 - 3);
          EXPECT_LE(rect.x1, tight.x1 + 3);
          EXPECT_LE(rect.y1, tight.y1 + 3);
        }
      }
  EXPECT_GT(checked, 10000);
}

TEST(Sampling, FootprintIsTheWholeImageWhenTheBoxReachesBehindTheEye) {
  Camera camera;  // at (0, -1, 0) looking along +y
  const RayGenerator rays(camera, 40, 30);
  const PixelRect rect = rays.footprint({-1.0, -3.0, -1.0}, {1.0, 2.0, 1.0});
  EXPECT_EQ(rect.x0, 0);
  EXPECT_EQ(rect.y0, 0);
  EXPECT_EQ(rect.x1, 40);
  EXPECT_EQ(rect.y1, 30);
  // In front of the eye, a small box covers a small rectangle around the image centre.
  const PixelRect ahead = rays.footprint({-0.01, 4.0, -0.01}, {0.01, 4.02, 0.01});
  EXPECT_LE(ahead.x1 - ahead.x0, 6);
  EXPECT_LE(ahead.y1 - ahead.y0, 6);
  EXPECT_TRUE(ahead.contains(20, 15));
}

TEST(Sampling, AxisAlignedRayOnSharedFaceCountsOnce) {
  // A ray running exactly along the plane x = 5 shared by two blocks.
  const OwnedBox left{{0, 0, 0}, {5, 10, 10}, {false, true, true}};
  const OwnedBox right{{5, 0, 0}, {10, 10, 10}, {true, true, true}};
  LatticeRay ray;
  ray.origin = {5.0, -3.0, 4.0};
  ray.direction = {0.0, 1.0, 0.0};
  ray.dt = 0.5;
  EXPECT_EQ(ownedSpan(ray, left).count(), 0);
  EXPECT_EQ(ownedSpan(ray, right).count(), 21);  // y = 0, 0.5, ..., 10
}

TEST(Sampling, NearPlaneClipsSamples) {
  const OwnedBox box{{0, 0, 0}, {10, 10, 10}, {true, true, true}};
  LatticeRay ray;
  ray.origin = {5.0, 5.0, -5.0};
  ray.direction = {0.0, 0.0, 1.0};
  ray.dt = 1.0;
  ray.tNear = 8.0;
  const SampleSpan span = ownedSpan(ray, box);
  EXPECT_EQ(span.first, 8);
  EXPECT_EQ(span.last, 15);
}

TEST(Sampling, WorldStepUsesTheSmallestSpacing) {
  Geometry g;
  g.spacing = {3.2, 3.2, 1.5};
  EXPECT_DOUBLE_EQ(worldStep(g, 0.5), 0.75);
}

}  // namespace
}  // namespace vl3
