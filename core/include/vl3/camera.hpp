// Cameras (perspective and orthographic) and the per-pixel primary rays, in
// double precision so that every backend starts from the same rays.
#pragma once
#include <glm/glm.hpp>
#include <string>

#include "vl3/image.hpp"
#include "vl3/names.hpp"
#include "vl3/volume.hpp"

namespace vl3 {

enum class Projection { Perspective, Orthographic };
inline constexpr NamedValue<Projection> kProjectionNames[] = {{Projection::Perspective, "perspective"},
                                                              {Projection::Orthographic, "orthographic"}};
// A flag's projection name; throws vl3::Error naming `where` and the choices.
Projection parseProjection(const std::string& text, const std::string& where);

struct Camera {
  Projection projection = Projection::Perspective;
  glm::dvec3 eye{0.0, -1.0, 0.0};
  glm::dvec3 target{0.0, 0.0, 0.0};
  glm::dvec3 up{0.0, 0.0, 1.0};
  double fovYDegrees = 30.0;  // perspective: vertical field of view
  double orthoHeight = 1.0;   // orthographic: world height of the view
  double nearDistance = 0.0;  // samples closer than this to the eye are clipped
};

// A camera on an orbit around the volume centre that frames the whole volume:
// azimuth turns about +Z from the front view (looking along +Y), elevation tilts up.
Camera orbitCamera(const Geometry& geometry, double azimuthDegrees, double elevationDegrees, double aspect,
                   Projection projection = Projection::Perspective, double fovYDegrees = 30.0);

struct Ray {
  glm::dvec3 origin;
  glm::dvec3 direction;  // unit length; t is measured in world units along it
};

// The camera basis rays are built from; device backends that generate rays
// themselves start from these same doubles.
struct RayBasis {
  glm::dvec3 forward{}, right{}, up{};
  double halfHeight = 0.0;  // tan(fov/2) for perspective, world half height for ortho
  double halfWidth = 0.0;
};

// Precomputes the camera basis; ray(px, py) gives the ray through pixel centre (px, py),
// row 0 at the top of the image.
class RayGenerator {
 public:
  RayGenerator(const Camera& camera, int width, int height);
  Ray ray(int px, int py) const;
  const RayBasis& basis() const { return basis_; }
  // A rectangle holding every pixel whose ray can meet the world box [lo, hi]: the box's
  // corners projected, widened by a pixel for rounding (the box projects inside their
  // hull). The whole image when a corner lies at or behind the eye's plane.
  PixelRect footprint(const glm::dvec3& lo, const glm::dvec3& hi) const;

 private:
  Camera camera_;
  int width_;
  int height_;
  RayBasis basis_;
};

}  // namespace vl3
