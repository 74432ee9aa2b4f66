// The reference backend against closed forms: a constant-extinction slab
// (Beer-Lambert) and a linear ramp under a linear opacity ramp.
#include <gtest/gtest.h>

#include <cmath>

#include "reference_renderer.hpp"
#include "test_support.hpp"

namespace vl3 {
namespace {

// One orthographic ray along +X through (x, 4, 4) into a volume whose x extent is
// [0, length]; the eye sits half a step off the lattice so no sample lies on a face.
Camera slabCamera(double step) {
  Camera camera;
  camera.projection = Projection::Orthographic;
  camera.eye = {-(40.0 * step + 0.5 * step), 4.0, 4.0};
  camera.target = {0.0, 4.0, 4.0};
  camera.orthoHeight = 1.0;
  return camera;
}

Volume constantVolume(double value, std::int64_t length) {
  Volume volume(Geometry{{length + 1, 9, 9}, {1, 1, 1}, {0, 0, 0}}, VoxelType::Float32);
  for (std::int64_t z = 0; z < 9; ++z)
    for (std::int64_t y = 0; y < 9; ++y)
      for (std::int64_t x = 0; x <= length; ++x) volume.setValue(x, y, z, value);
  return volume;
}

// Renders one pixel with the reference backend in double precision.
glm::dvec4 referencePixel(const Volume& volume, const Camera& camera, const TransferFunction& tf, double step) {
  StageTimer timer;
  ReferenceRenderer renderer;
  renderer.setVolume(extractBlock(volume, Decomposition(volume.dims(), 1), 0), timer);
  return renderer.renderDouble(camera, RenderParams{&tf, step, 1.0}, 1, 1, timer).front();
}

TEST(Analytic, ConstantSlabMatchesBeerLambert) {
  const double alpha0 = 0.3, sigma = -std::log(1.0 - alpha0);
  const glm::dvec3 rgb(1.0, 0.5, 0.25);
  const TransferFunction tf({{0.0, rgb}}, {{0.0, alpha0}}, 1.0);
  for (std::int64_t length : {8, 32}) {
    const Volume slab = constantVolume(100.0, length);
    for (double step : {1.0, 0.5, 0.1, 0.03125}) {
      const glm::dvec4 pixel = referencePixel(slab, slabCamera(step), tf, step);
      const double transmittance = std::exp(-sigma * static_cast<double>(length));
      EXPECT_NEAR((1.0 - pixel.a) / transmittance, 1.0, 1e-9) << "length " << length << " step " << step;
      EXPECT_NEAR(pixel.g / (rgb.g * (1.0 - transmittance)), 1.0, 1e-9);
    }
  }
  // The float image of the pipeline agrees to float precision.
  const Image image = test::renderVolume("reference", constantVolume(100.0, 8), slabCamera(0.5), tf, 1, 1, 0.5);
  EXPECT_NEAR(image.at(0, 0).a, 1.0 - std::exp(-sigma * 8.0), 1e-7);
}

TEST(Analytic, LinearRampMatchesTheClosedFormIntegral) {
  // v(x) = x on [0, 32]; opacity rises linearly to 0.05 at v = 32 (unit distance 1);
  // white emission. Then alpha = 1 - exp(-integral of sigma), sigma(v) = -ln(1 - 0.05 v / 32),
  // and that integral is (32 / 0.05) [(1 - u) ln(1 - u) + u] at u = 0.05.
  Volume ramp(Geometry{{33, 5, 5}, {1, 1, 1}, {0, 0, 0}}, VoxelType::Float64);
  for (std::int64_t z = 0; z < 5; ++z)
    for (std::int64_t y = 0; y < 5; ++y)
      for (std::int64_t x = 0; x < 33; ++x) ramp.setValue(x, y, z, static_cast<double>(x));
  const TransferFunction tf({{0.0, {1, 1, 1}}}, {{0.0, 0.0}, {32.0, 0.05}}, 1.0);
  const double u = 0.05;
  const double optical = (32.0 / u) * ((1.0 - u) * std::log(1.0 - u) + u);
  const double expected = 1.0 - std::exp(-optical);
  Camera camera = slabCamera(0.125);
  camera.eye.y = camera.target.y = 2.0;
  camera.eye.z = camera.target.z = 2.0;
  const glm::dvec4 pixel = referencePixel(ramp, camera, tf, 0.125);
  EXPECT_NEAR(pixel.a, expected, 1e-6);
  EXPECT_NEAR(pixel.g, expected, 1e-6);  // white emission: colour equals alpha
}

}  // namespace
}  // namespace vl3
