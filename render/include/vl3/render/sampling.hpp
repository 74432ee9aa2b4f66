// The one global sample lattice (docs/architecture.md, "Contracts"): sample k of a ray lies at
// t_k = k * dt from the camera, whatever block integrates it.
#pragma once
#include <cstdint>

#include "vl3/camera.hpp"
#include "vl3/decomposition.hpp"

namespace vl3 {

// A primary ray expressed in the global index space of a volume.
struct LatticeRay {
  glm::dvec3 origin{0.0};     // index-space position at t = 0
  glm::dvec3 direction{0.0};  // index-space displacement per world unit of t
  double dt = 1.0;            // world distance between samples
  double tNear = 0.0;         // no sample before this distance
};

// The world step for a sample spacing given in voxels (of the smallest spacing).
double worldStep(const Geometry& geometry, double stepVoxels);

LatticeRay toLattice(const Ray& ray, const Geometry& geometry, double dt, double tNear);

inline glm::dvec3 samplePosition(const LatticeRay& ray, std::int64_t k) {
  const double t = static_cast<double>(k) * ray.dt;
  return ray.origin + t * ray.direction;
}

// Inclusive range of sample indices; empty when last < first.
struct SampleSpan {
  std::int64_t first = 0;
  std::int64_t last = -1;
  std::int64_t count() const { return last >= first ? last - first + 1 : 0; }
};

// Exactly the samples whose positions (as samplePosition computes them) lie in the box.
// Every backend uses this, so 1 block and N blocks take the same samples.
SampleSpan ownedSpan(const LatticeRay& ray, const OwnedBox& box);

}  // namespace vl3
