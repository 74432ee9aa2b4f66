// The global sample lattice: owned spans hold exactly the samples inside a box,
// and adjacent boxes neither share nor drop a sample.
#include "vl3/sampling.hpp"

#include <gtest/gtest.h>

#include <random>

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
