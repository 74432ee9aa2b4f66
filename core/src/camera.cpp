// Orbit framing and primary rays. Framing fits the volume's bounding sphere in
// the narrower of the two fields of view, so every orbit frame shows all of it.
#include "vl3/camera.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "vl3/error.hpp"

namespace vl3 {
namespace {
double radians(double degrees) { return degrees * std::numbers::pi / 180.0; }
}  // namespace

Projection parseProjection(const std::string& text, const std::string& where) {
  if (const auto projection = valueNamed(kProjectionNames, text)) return *projection;
  fail(where, "expected " + namesListed(kProjectionNames) + ", got '" + text + "'");
}

Camera orbitCamera(const Geometry& geometry, double azimuthDegrees, double elevationDegrees, double aspect,
                   Projection projection, double fovYDegrees) {
  const glm::dvec3 lo = geometry.worldMin();
  const glm::dvec3 hi = geometry.worldMax();
  const glm::dvec3 centre = 0.5 * (lo + hi);
  const double radius = std::max(0.5 * glm::length(hi - lo), 1e-12);
  const double az = radians(azimuthDegrees);
  const double el = radians(elevationDegrees);
  // Azimuth 0, elevation 0: the camera sits at -Y and looks along +Y, Z up.
  const glm::dvec3 toEye(std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az), std::sin(el));

  Camera camera;
  camera.projection = projection;
  camera.fovYDegrees = fovYDegrees;
  camera.target = centre;
  camera.up = std::abs(std::sin(el)) > 0.999 ? glm::dvec3(0.0, 1.0, 0.0) : glm::dvec3(0.0, 0.0, 1.0);
  const double halfY = radians(fovYDegrees) / 2.0;
  const double halfX = std::atan(std::tan(halfY) * aspect);
  const double halfFov = std::min(halfY, halfX);
  const double distance = radius / std::sin(halfFov);
  camera.eye = centre + distance * toEye;
  camera.orthoHeight = 2.0 * radius * std::max(1.0, 1.0 / aspect);
  return camera;
}

RayGenerator::RayGenerator(const Camera& camera, int width, int height)
    : camera_(camera), width_(width), height_(height) {
  RayBasis& b = basis_;
  b.forward = glm::normalize(camera.target - camera.eye);
  glm::dvec3 upHint = camera.up;
  if (glm::length(glm::cross(b.forward, upHint)) < 1e-12)
    upHint = std::abs(b.forward.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
  b.right = glm::normalize(glm::cross(b.forward, upHint));
  b.up = glm::cross(b.right, b.forward);
  const double aspect = static_cast<double>(width) / static_cast<double>(height);
  if (camera.projection == Projection::Perspective) {
    b.halfHeight = std::tan(radians(camera.fovYDegrees) / 2.0);
  } else {
    b.halfHeight = camera.orthoHeight / 2.0;
  }
  b.halfWidth = b.halfHeight * aspect;
}

Ray RayGenerator::ray(int px, int py) const {
  const RayBasis& b = basis_;
  const double sx = (2.0 * (px + 0.5) / width_ - 1.0) * b.halfWidth;
  const double sy = (1.0 - 2.0 * (py + 0.5) / height_) * b.halfHeight;
  if (camera_.projection == Projection::Perspective)
    return {camera_.eye, glm::normalize(b.forward + sx * b.right + sy * b.up)};
  return {camera_.eye + sx * b.right + sy * b.up, b.forward};
}

PixelRect RayGenerator::footprint(const glm::dvec3& lo, const glm::dvec3& hi) const {
  const RayBasis& b = basis_;
  const PixelRect whole{0, 0, width_, height_};
  double xMin = std::numeric_limits<double>::infinity(), xMax = -xMin, yMin = xMin, yMax = -xMin;
  for (int corner = 0; corner < 8; ++corner) {
    const glm::dvec3 p(corner & 1 ? hi.x : lo.x, corner & 2 ? hi.y : lo.y, corner & 4 ? hi.z : lo.z);
    const glm::dvec3 d = p - camera_.eye;
    double sx = glm::dot(d, b.right), sy = glm::dot(d, b.up);
    if (camera_.projection == Projection::Perspective) {
      const double depth = glm::dot(d, b.forward);
      if (!(depth > 1e-9 * glm::length(d))) return whole;  // the projection is unbounded
      sx /= depth;
      sy /= depth;
    }
    // The inverse of ray(): the pixel whose centre's ray passes through p.
    const double px = (sx / b.halfWidth + 1.0) * 0.5 * width_ - 0.5;
    const double py = (1.0 - sy / b.halfHeight) * 0.5 * height_ - 0.5;
    if (!std::isfinite(px) || !std::isfinite(py)) return whole;
    xMin = std::min(xMin, px);
    xMax = std::max(xMax, px);
    yMin = std::min(yMin, py);
    yMax = std::max(yMax, py);
  }
  auto clampTo = [](double v, int n) { return static_cast<int>(std::clamp(v, 0.0, static_cast<double>(n))); };
  return {clampTo(std::floor(xMin) - 1.0, width_), clampTo(std::floor(yMin) - 1.0, height_),
          clampTo(std::ceil(xMax) + 2.0, width_), clampTo(std::ceil(yMax) + 2.0, height_)};
}

}  // namespace vl3
