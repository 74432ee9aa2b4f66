// Block footprints, their bounding rectangles and samples per rank for the model's refinements:
// a subsampled grid of camera rays clipped against each block's owned box (slab test).
#include <algorithm>
#include <cmath>
#include <limits>

#include "vl3/decomposition.hpp"
#include "vl3/model/model.hpp"
#include "vl3/render/sampling.hpp"

namespace vl3::model {
namespace {

// Length of the ray inside [lo, hi] (world units), 0 if it misses; t >= 0 only.
double chord(const Ray& ray, const glm::dvec3& lo, const glm::dvec3& hi) {
  double enter = 0.0, exit = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (ray.direction[a] == 0.0) {
      if (ray.origin[a] < lo[a] || ray.origin[a] > hi[a]) return 0.0;
      continue;
    }
    double t0 = (lo[a] - ray.origin[a]) / ray.direction[a], t1 = (hi[a] - ray.origin[a]) / ray.direction[a];
    if (t0 > t1) std::swap(t0, t1);
    enter = std::max(enter, t0);
    exit = std::min(exit, t1);
  }
  return exit > enter ? exit - enter : 0.0;
}

}  // namespace

void measureBlockFootprints(Problem& p, const Geometry& geometry, const Camera& camera, int width, int height,
                            double stepVoxels) {
  const Decomposition decomposition(geometry.dims, p.N);
  const RayGenerator rays(camera, width, height);
  const int stride = std::max(1, std::max(width, height) / 256);
  const double perRay = static_cast<double>(stride) * stride;  // pixels each cast ray stands for
  const double step = worldStep(geometry, stepVoxels);
  p.footprints.assign(static_cast<std::size_t>(p.N), 0.0);
  p.samplesPerRank.assign(static_cast<std::size_t>(p.N), 0.0);
  p.activeRects.assign(static_cast<std::size_t>(p.N), PixelRect{});
  p.width = width;
  p.height = height;
  p.order = decomposition.visibilityOrder(camera, geometry);
  double hitRays = 0, totalSamples = 0;
  for (int py = stride / 2; py < height; py += stride)
    for (int px = stride / 2; px < width; px += stride) {
      const Ray ray = rays.ray(px, py);
      for (const auto& block : decomposition.blocks()) {
        const auto box = block.ownedBox();
        const double length =
            chord(ray, geometry.origin + box.lo * geometry.spacing, geometry.origin + box.hi * geometry.spacing);
        if (length <= 0) continue;
        const auto r = static_cast<std::size_t>(block.id);
        p.footprints[r] += perRay;
        // The pixels this ray stands for, within the frame: the footprint's bounding box.
        const int x0 = px - stride / 2, y0 = py - stride / 2;
        p.activeRects[r] =
            unite(p.activeRects[r], intersect({x0, y0, x0 + stride, y0 + stride}, {0, 0, width, height}));
        p.samplesPerRank[r] += perRay * length / step;
        hitRays += perRay;
        totalSamples += perRay * length / step;
      }
    }
  p.Samples_Ray = hitRays > 0 ? totalSamples / hitRays : 0.0;
}

}  // namespace vl3::model
