// The TBB backend's approximations and shortcuts: empty-space skipping decided per
// render (a new transfer function never hides data) and settable early termination.
#include <gtest/gtest.h>

#include <cmath>

#include "test_support.hpp"
#include "vl3/loaders/synthetic.hpp"

namespace vl3 {
namespace {

TEST(TbbFeatures, ChangingTheTransferFunctionNeverHidesData) {
  const Volume volume = makeSyntheticVolume("marschner-lobb", {48, 48, 48}, VoxelType::UInt8);
  const Camera camera = orbitCamera(volume.geometry(), 30, 20, 1.0);
  // Low values visible only: most cells are empty for the high band, and vice versa.
  const TransferFunction low({{0, {0, 0, 1}}, {255, {0, 0, 1}}}, {{0, 0.6}, {80, 0.6}, {81, 0.0}, {255, 0.0}},
                             std::nullopt);
  const TransferFunction high({{0, {1, 0, 0}}, {255, {1, 0, 0}}}, {{0, 0.0}, {170, 0.0}, {171, 0.6}, {255, 0.6}},
                              std::nullopt);
  StageTimer timer;
  InProcessBlocks reused(builtinRegistries(), "tbb", volume, 1, timer);
  StageTimer lowTimer;
  reused.render(camera, RenderParams{&low, 1.0, 1.0}, 64, 64, lowTimer);
  EXPECT_GT(lowTimer.counter("macrocells_empty"), 0) << "the scene must exercise skipping";
  const Image afterChange = reused.render(camera, RenderParams{&high, 1.0, 1.0}, 64, 64, timer);
  const Image fresh = test::renderVolume("tbb", volume, camera, high, 64, 64, 1.0, 1, 1.0);
  EXPECT_EQ(test::compareImages(afterChange, fresh).maxAbsFloat, 0.0);
  const Image expected = test::renderVolume("reference", volume, camera, high, 64, 64, 1.0, 1, 1.0);
  EXPECT_LE(test::compareImages(afterChange, expected).maxAbs8, 2.0);
}

TEST(TbbFeatures, EarlyTerminationThresholdIsHonoured) {
  const Volume volume = makeSyntheticVolume("field", {40, 40, 40}, VoxelType::UInt16);
  const Camera camera = orbitCamera(volume.geometry(), 60, 10, 1.0);
  const TransferFunction tf({{0, {1, 1, 1}}, {65535, {1, 0.5, 0.2}}}, {{0, 0.2}, {65535, 0.6}}, std::nullopt);
  const Image exact = test::renderVolume("reference", volume, camera, tf, 48, 48);
  for (double threshold : {0.5, 0.9, 0.99}) {
    StageTimer timer;
    InProcessBlocks renderer(builtinRegistries(), "tbb", volume, 1, timer);
    const Image cut = renderer.render(camera, RenderParams{&tf, 1.0, threshold}, 48, 48, timer);
    EXPECT_GT(timer.counter("rays_terminated_early"), 0) << threshold;
    for (std::size_t i = 0; i < cut.pixelCount(); ++i) {
      const float full = exact.pixels()[i].a, partial = cut.pixels()[i].a;
      // A ray stops as soon as it reaches the threshold, having lost at most 1 - threshold
      // (3e-3 covers float and table rounding against the double reference).
      EXPECT_LE(partial, full + 3e-3f);
      EXPECT_GE(partial, std::min(full, static_cast<float>(threshold)) - 3e-3f) << threshold;
    }
  }
}

TEST(TbbFeatures, ThreadCountChangesNothingButSpeed) {
  const Volume volume = makeSyntheticVolume("field", {40, 40, 40}, VoxelType::UInt8);
  const Camera camera = orbitCamera(volume.geometry(), 20, 30, 1.0);
  const TransferFunction tf = TransferFunction::ramp(0, 255, 0.4);
  StageTimer timer;
  InProcessBlocks renderer(builtinRegistries(), "tbb", volume, 1, timer);
  const Image all = renderer.render(camera, RenderParams{&tf, 1.0, 0.999, 0}, 64, 64, timer);
  const Image one = renderer.render(camera, RenderParams{&tf, 1.0, 0.999, 1}, 64, 64, timer);
  EXPECT_EQ(test::compareImages(all, one).maxAbsFloat, 0.0);
}

TEST(Framing, DefaultCameraShowsTheWholeVolume) {
  Geometry geometry;
  geometry.dims = {64, 30, 90};
  geometry.spacing = {1.0, 2.0, 0.5};
  for (double aspect : {1.0, 0.5, 2.0})
    for (double az : {0.0, 45.0, 130.0, 250.0})
      for (double el : {-60.0, 0.0, 35.0, 89.0}) {
        const Camera camera = orbitCamera(geometry, az, el, aspect);
        const glm::dvec3 forward = glm::normalize(camera.target - camera.eye);
        const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.up));
        const glm::dvec3 up = glm::cross(right, forward);
        const double tanY = std::tan(camera.fovYDegrees * M_PI / 360.0), tanX = tanY * aspect;
        for (int corner = 0; corner < 8; ++corner) {
          const glm::dvec3 lo = geometry.worldMin(), hi = geometry.worldMax();
          const glm::dvec3 p(corner & 1 ? hi.x : lo.x, corner & 2 ? hi.y : lo.y, corner & 4 ? hi.z : lo.z);
          const glm::dvec3 d = p - camera.eye;
          const double depth = glm::dot(d, forward);
          ASSERT_GT(depth, 0.0);
          EXPECT_LE(std::abs(glm::dot(d, right)) / depth, tanX + 1e-9) << az << " " << el << " " << aspect;
          EXPECT_LE(std::abs(glm::dot(d, up)) / depth, tanY + 1e-9) << az << " " << el << " " << aspect;
        }
      }
}

}  // namespace
}  // namespace vl3
