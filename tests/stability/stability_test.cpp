// Hard cases on every backend that runs here and every compositor: each asserts a value
// (a closed form, the reference backend, or a bound derived here), with a note on what a
// naive renderer gets wrong. The cases and bounds are listed in docs/stability.md.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <mutex>

#include "test_support.hpp"
#include "vl3/communicator.hpp"
#include "vl3/synthetic.hpp"

namespace vl3 {
namespace {

using test::availableBackends;

// One orthographic ray along +x through the middle of a slab whose x extent is [0, length].
Camera slabCamera(double length) {
  Camera camera;
  camera.projection = Projection::Orthographic;
  camera.eye = {-3.3 * length - 0.37, 4.0, 4.0};
  camera.target = {0.0, 4.0, 4.0};
  camera.orthoHeight = 0.5;
  return camera;
}

Volume constantSlab(double value, std::int64_t length, VoxelType type = VoxelType::Float32) {
  Volume volume(Geometry{{length + 1, 9, 9}, {1, 1, 1}, {0, 0, 0}}, type);
  for (std::int64_t z = 0; z < 9; ++z)
    for (std::int64_t y = 0; y < 9; ++y)
      for (std::int64_t x = 0; x <= length; ++x) volume.setValue(x, y, z, value);
  return volume;
}

bool allFinite(const Image& image) {
  for (const auto& p : image.pixels())
    if (!std::isfinite(p.r) || !std::isfinite(p.g) || !std::isfinite(p.b) || !std::isfinite(p.a)) return false;
  return true;
}

bool isLlvmpipe() {
  const auto renderer = builtinRegistries().backends.create("glsl", "backend");
  return renderer->deviceName().find("llvmpipe") != std::string::npos;
}

// 1. Tiny steps. Naive: alpha per sample as 1 - (1 - a)^dt cancels to 0 in float when dt is
// tiny, so the slab vanishes; and 80,000 float products drift. Bound: relative error of the
// transmittance <= 1e-4 against exp(-sigma L).
TEST(Stability, TinyStepsConvergeToBeerLambert) {
  const double alpha0 = 0.05, sigma = -std::log1p(-alpha0);
  const TransferFunction tf({{0.0, {1.0, 0.5, 0.25}}}, {{0.0, alpha0}}, 1.0);
  const std::int64_t length = 8;
  const double transmittance = std::exp(-sigma * static_cast<double>(length));
  for (const auto& backend : availableBackends()) {
    if (backend == "glsl" && isLlvmpipe()) {
      // llvmpipe ends a shader after 65,535 loop iterations: 80,000 samples must be refused, not cut.
      test::expectErrorMentioning(
          [&] { test::renderVolume(backend, constantSlab(100.0, length), slabCamera(length), tf, 1, 1, 1e-4, 1, 1.0); },
          {"65,535", "llvmpipe", "--step"});
      // At 3e-4 voxel (46,000 samples along the longest ray) it runs, and converges as the others.
      const Image image =
          test::renderVolume(backend, constantSlab(100.0, length), slabCamera(length), tf, 1, 1, 3e-4, 1, 1.0);
      EXPECT_NEAR((1.0 - image.at(0, 0).a) / transmittance, 1.0, 1e-4) << backend << " at 3e-4";
      continue;
    }
    const Image image =
        test::renderVolume(backend, constantSlab(100.0, length), slabCamera(length), tf, 1, 1, 1e-4, 1, 1.0);
    const Rgba p = image.at(0, 0);
    EXPECT_NEAR((1.0 - p.a) / transmittance, 1.0, 1e-4) << backend;
    EXPECT_NEAR(p.g / (0.5 * (1.0 - transmittance)), 1.0, 1e-4) << backend;
  }
}

// 2. Huge extinction. Naive: exp(-sigma dt) underflows or sigma is inf, giving inf * 0 = NaN
// colour, or alpha stays just under 1. Values: alpha exactly 1, colour exactly the emission.
TEST(Stability, HugeExtinctionSaturatesExactly) {
  for (double opacity : {1.0, 1.0 - 1e-12}) {  // sigma = inf, and sigma = 27.6 per unit
    const TransferFunction tf({{0.0, {0.2, 0.4, 0.8}}}, {{0.0, opacity}}, 1e-3);  // per 1/1000 voxel: sigma >= 2.7e4
    for (const auto& backend : availableBackends())
      for (double step : {1e-3, 1.0, 4.0}) {
        const Image image = test::renderVolume(backend, constantSlab(100.0, 8), slabCamera(8), tf, 1, 1, step, 1, 1.0);
        ASSERT_TRUE(allFinite(image)) << backend;
        const Rgba p = image.at(0, 0);
        EXPECT_EQ(p.a, 1.0f) << backend << " opacity " << opacity << " step " << step;
        EXPECT_NEAR(p.b, 0.8, 1e-6) << backend;
      }
  }
}

// 3. Step and scale invariance. Naive: opacity per sample rather than per distance makes the
// image depend on the step; absolute epsilons break at spacing 1000 or 0.001.
TEST(Stability, SameImageAtEveryWorldScaleAndConvergingSteps) {
  Volume base = makeSyntheticVolume("marschner-lobb", {33, 33, 33}, VoxelType::Float32);
  const ValueRange range = computeRange(base);
  const TransferFunction tf = TransferFunction::ramp(range.min, range.max, 0.3);
  for (const auto& backend : availableBackends()) {
    const Image unit =
        test::renderVolume(backend, base, orbitCamera(base.geometry(), 30, 20, 1.0), tf, 48, 48, 0.5, 1, 1.0);
    for (double scale : {1000.0, 0.001}) {
      Volume scaled = base;
      scaled.geometry().spacing *= scale;
      scaled.geometry().origin = glm::dvec3(-7.0 * scale);
      const Image image =
          test::renderVolume(backend, scaled, orbitCamera(scaled.geometry(), 30, 20, 1.0), tf, 48, 48, 0.5, 1, 1.0);
      EXPECT_LE(test::compareImages(unit, image).maxAbsFloat, 2e-4) << backend << " at scale " << scale;
    }
    // Halving the step: the change shrinks with the step (first-order quadrature at least).
    std::vector<double> changes;
    Image previous =
        test::renderVolume(backend, base, orbitCamera(base.geometry(), 30, 20, 1.0), tf, 48, 48, 2.0, 1, 1.0);
    for (double step : {1.0, 0.5, 0.25}) {
      const Image image =
          test::renderVolume(backend, base, orbitCamera(base.geometry(), 30, 20, 1.0), tf, 48, 48, step, 1, 1.0);
      changes.push_back(test::compareImages(previous, image).maxAbsFloat);
      previous = image;
    }
    EXPECT_LT(changes[1], 0.75 * changes[0]) << backend;
    EXPECT_LT(changes[2], 0.75 * changes[1]) << backend;
  }
}

// 4. Deep compositing: 256 layers of alpha 1e-3. Naive: blending in arbitrary order, or
// un-premultiplied float accumulation, drifts. Bound 1e-5 against a double composite; the
// first and last layers swapped must be detected (difference ~2e-4).
std::vector<std::string> compositorNames() {
  std::vector<std::string> names;
  for (const auto* entry : builtinRegistries().compositors.entries()) names.push_back(entry->name);
  return names;
}

TEST(Stability, DeepCompositingOf256LowAlphaLayers) {
  constexpr int kLayers = 256, kSide = 8;
  std::vector<Image> layers;
  for (int i = 0; i < kLayers; ++i) {
    Image layer(kSide, kSide);
    const float a = 1e-3f;
    for (auto& p : layer.pixels())
      p = Rgba{a * (i % 2 == 0 ? 1.0f : 0.0f), a * static_cast<float>(i) / kLayers, a * 0.5f, a};
    layers.push_back(layer);
  }
  std::vector<int> order(kLayers);
  for (int i = 0; i < kLayers; ++i) order[static_cast<std::size_t>(i)] = (i * 37) % kLayers;  // a visibility order
  // The double-precision composite, front to back in `order`.
  glm::dvec4 expected(0.0);
  for (int id : order) {
    const Rgba& p = layers[static_cast<std::size_t>(id)].at(0, 0);
    expected += (1.0 - expected.a) * glm::dvec4(p.r, p.g, p.b, p.a);
  }
  for (const auto& name : compositorNames()) {
    for (bool swapped : {false, true}) {
      std::vector<int> used = order;
      if (swapped) std::swap(used.front(), used.back());
      Image result(kSide, kSide);
      std::mutex mutex;
      runInProcess(kLayers, [&](Communicator& comm) {
        auto compositor = builtinRegistries().compositors.create(name, "compositor");
        StageTimer timer;
        Image mine(kSide, kSide);
        compositor->composite(comm, layers[static_cast<std::size_t>(comm.rank())], used, {}, mine, timer);
        std::lock_guard lock(mutex);
        if (comm.rank() == 0) result = std::move(mine);
      });
      double worst = 0.0;
      for (const auto& p : result.pixels())
        worst = std::max({worst, std::abs(p.r - expected.r), std::abs(p.g - expected.g), std::abs(p.a - expected.a)});
      if (swapped)
        EXPECT_GT(worst, 1e-5) << name << ": a wrong order must not pass";
      else
        EXPECT_LE(worst, 1e-5) << name;
    }
  }
}

}  // namespace
}  // namespace vl3
