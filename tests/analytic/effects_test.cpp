// Effects on the reference backend against closed forms: shaded sphere normals, a known
// maximum, a clipped slab, iso crossings of a ramp; convergence order and pre-integration.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "reference_renderer.hpp"
#include "test_support.hpp"
#include "vl3/loaders/synthetic.hpp"

namespace vl3 {
namespace {

std::vector<glm::dvec4> referenceImage(const Volume& volume, const Camera& camera, const TransferFunction& tf,
                                       const Effects& effects, double step, int width, int height) {
  StageTimer timer;
  ReferenceRenderer renderer;
  renderer.setVolume(extractBlock(volume, Decomposition(volume.dims(), 1, effects.ghostVoxels(step)), 0), timer);
  RenderParams params{&tf, step, 1.0};
  params.effects = &effects;
  return renderer.renderDouble(camera, params, width, height, timer);
}

Camera orthographicAlongX(double y, double z, double height) {
  Camera camera;
  camera.projection = Projection::Orthographic;
  camera.eye = {-40.25, y, z};
  camera.target = {0.0, y, z};
  camera.orthoHeight = height;
  return camera;
}

// v = R - |p - c|: the iso surface v = R - r is a sphere of radius r about c.
Volume sphereField(std::int64_t n, double radius) {
  Volume volume(Geometry{{n, n, n}, {1, 1, 1}, {0, 0, 0}}, VoxelType::Float32);
  const glm::dvec3 centre(static_cast<double>(n - 1) / 2.0);
  for (std::int64_t z = 0; z < n; ++z)
    for (std::int64_t y = 0; y < n; ++y)
      for (std::int64_t x = 0; x < n; ++x) volume.setValue(x, y, z, radius - glm::length(glm::dvec3(x, y, z) - centre));
  return volume;
}

// Every gradient rule: the cone's differences are exact away from its apex, and the
// precomputed and trilinear rules blend or differentiate the same sampled cone.
TEST(AnalyticEffects, ShadedSphereFollowsTheAnalyticNormal) {
  const std::int64_t n = 41;
  const double big = 30.0, r = 12.0;
  const Volume volume = sphereField(n, big);
  const TransferFunction tf({{0.0, {1.0, 1.0, 1.0}}}, {{0.0, 1.0}}, 1.0);
  for (const GradientMethod method :
       {GradientMethod::Central, GradientMethod::Precomputed, GradientMethod::Trilinear}) {
    Effects effects;
    effects.mode = RayMode::Isosurface;
    effects.isoValue = big - r;
    effects.shading.enabled = true;
    effects.shading.gradient = method;
    effects.shading.ambient = 0.0;
    effects.shading.diffuse = 1.0;
    effects.shading.specular = 0.0;
    // Orthographic along +x over the sphere's disc: with a headlight, diffuse = |N . V| = cos.
    const int side = 33;
    const double height = 30.0, centre = 20.0;
    const auto image = referenceImage(volume, orthographicAlongX(centre, centre, height), tf, effects, 0.5, side, side);
    int checked = 0;
    double worst = 0.0;
    for (int py = 0; py < side; ++py)
      for (int px = 0; px < side; ++px) {
        // Pixel centres of the orthographic image, in the y-z plane.
        const double sy = (2.0 * (px + 0.5) / side - 1.0) * height / 2.0;
        const double sz = (1.0 - 2.0 * (py + 0.5) / side) * height / 2.0;
        const double d2 = sy * sy + sz * sz;
        const glm::dvec4& pixel = image[static_cast<std::size_t>(py * side + px)];
        if (d2 > 0.8 * r * r) continue;  // the rim: gradients of a sampled cone are least exact there
        ASSERT_NEAR(pixel.a, 1.0, 1e-12);
        worst = std::max(worst, std::abs(pixel.r - std::sqrt(r * r - d2) / r));
        ++checked;
      }
    EXPECT_GT(checked, 200);
    EXPECT_LT(worst, method == GradientMethod::Trilinear ? 0.03 : 0.01) << gradientMethodName(method);
  }
}

TEST(AnalyticEffects, GradientThresholdLeavesFlatRegionsUnshaded) {
  Volume volume(Geometry{{17, 9, 9}, {1, 1, 1}, {0, 0, 0}}, VoxelType::Float32);
  for (std::int64_t z = 0; z < 9; ++z)
    for (std::int64_t y = 0; y < 9; ++y)
      for (std::int64_t x = 0; x < 17; ++x) volume.setValue(x, y, z, 100.0 + 0.01 * static_cast<double>(x));
  const TransferFunction tf({{0.0, {0.8, 0.6, 0.4}}}, {{0.0, 0.2}}, 1.0);
  Effects plain, shaded;
  shaded.shading.enabled = true;
  shaded.shading.ambient = 0.1;
  shaded.shading.gradientThreshold = 0.5;  // the ramp's gradient is 0.01 per voxel
  const Camera camera = orthographicAlongX(4.0, 4.0, 1.0);
  const auto a = referenceImage(volume, camera, tf, plain, 0.5, 1, 1).front();
  const auto b = referenceImage(volume, camera, tf, shaded, 0.5, 1, 1).front();
  EXPECT_NEAR(glm::length(a - b), 0.0, 1e-12);
  // Above the threshold it is shaded: N = V = L, so each sample's colour c becomes
  // min(c (ambient + diffuse) + specular, 1), the same factor at every sample.
  shaded.shading.gradientThreshold = 0.001;
  const auto c = referenceImage(volume, camera, tf, shaded, 0.5, 1, 1).front();
  EXPECT_NEAR(c.r / a.r, (0.8 * 0.8 + 0.2) / 0.8, 1e-9);
  EXPECT_NEAR(c.g / a.g, (0.6 * 0.8 + 0.2) / 0.6, 1e-9);
}

// 50 everywhere but one voxel of 200 at (21, 4, 4).
Volume peakVolume() {
  Volume volume(Geometry{{33, 9, 9}, {1, 1, 1}, {0, 0, 0}}, VoxelType::Float32);
  for (std::int64_t z = 0; z < 9; ++z)
    for (std::int64_t y = 0; y < 9; ++y)
      for (std::int64_t x = 0; x < 33; ++x) volume.setValue(x, y, z, 50.0);
  volume.setValue(21, 4, 4, 200.0);
  return volume;
}

TEST(AnalyticEffects, MaximumIntensityFindsTheKnownMaximum) {
  const Volume volume = peakVolume();
  const TransferFunction tf({{0.0, {0.0, 0.0, 1.0}}, {255.0, {1.0, 0.0, 0.0}}}, {{0.0, 0.0}, {255.0, 0.9}}, 1.0);
  Effects effects;
  effects.mode = RayMode::MaximumIntensity;
  Camera camera = orthographicAlongX(4.0, 4.0, 1.0);
  camera.eye.x = -40.0;  // samples on integer x: one lands on the peak voxel
  const glm::dvec4 pixel = referenceImage(volume, camera, tf, effects, 1.0, 1, 1).front();
  const double opacity = 0.9 * 200.0 / 255.0;
  EXPECT_NEAR(pixel.a, opacity, 1e-12);
  EXPECT_NEAR(pixel.r, opacity * 200.0 / 255.0, 1e-12);
  EXPECT_NEAR(pixel.b, opacity * 55.0 / 255.0, 1e-12);
}

TEST(AnalyticEffects, NearestPointSamplingReadsVoxelsUnblended) {
  // Samples 0.4 voxel off the lattice: trilinear MIP misses the one-voxel peak, nearest hits it.
  const Volume volume = peakVolume();
  const TransferFunction tf({{0.0, {1.0, 1.0, 1.0}}}, {{0.0, 0.0}, {255.0, 1.0}}, 1.0);
  Effects mip;
  mip.mode = RayMode::MaximumIntensity;
  Camera camera = orthographicAlongX(4.0, 4.0, 1.0);
  camera.eye.x = -39.6;
  StageTimer timer;
  ReferenceRenderer renderer;
  renderer.setVolume(extractBlock(volume, Decomposition(volume.dims(), 1), 0), timer);
  RenderParams params{&tf, 1.0, 1.0};
  params.effects = &mip;
  const double blended = renderer.renderDouble(camera, params, 1, 1, timer).front().a;
  params.interpolation = Interpolation::Nearest;
  const double nearest = renderer.renderDouble(camera, params, 1, 1, timer).front().a;
  EXPECT_NEAR(nearest, 200.0 / 255.0, 1e-12);
  EXPECT_NEAR(blended, (50.0 + 0.6 * 150.0) / 255.0, 1e-9);  // the best sample sits 0.4 voxel off
}

TEST(AnalyticEffects, ClippedSlabTransmitsWhatIsLeft) {
  const std::int64_t length = 32;
  Volume volume(Geometry{{length + 1, 9, 9}, {1, 1, 1}, {0, 0, 0}}, VoxelType::Float32);
  for (std::int64_t z = 0; z < 9; ++z)
    for (std::int64_t y = 0; y < 9; ++y)
      for (std::int64_t x = 0; x <= length; ++x) volume.setValue(x, y, z, 100.0);
  const double alpha0 = 0.2, sigma = -std::log(1.0 - alpha0);
  const TransferFunction tf({{0.0, {1.0, 1.0, 1.0}}}, {{0.0, alpha0}}, 1.0);
  Effects effects;
  effects.clipPlanes.push_back({{12.0, 0.0, 0.0}, {1.0, 0.0, 0.0}});  // cuts x > 12 away
  effects.clipPlanes.push_back({{0.0, 0.0, 2.0}, {0.0, 0.0, -1.0}});  // cuts z < 2: not on this ray
  for (double step : {0.5, 0.25}) {
    Camera camera = orthographicAlongX(4.0, 4.0, 1.0);
    camera.eye.x = -(40.0 + 0.5) * step;  // samples half a step off the lattice
    const glm::dvec4 pixel = referenceImage(volume, camera, tf, effects, step, 1, 1).front();
    EXPECT_NEAR(1.0 - pixel.a, std::exp(-sigma * 12.0), 1e-9) << "step " << step;
  }
}

TEST(AnalyticEffects, IsoCrossingOfALinearRampWithinATenThousandthOfAVoxel) {
  // v(x) = 3 x sampled trilinearly (exact for a linear field) along a ray in x.
  auto ramp = [](double x) { return 3.0 * x; };
  for (double iso : {10.0, 31.7, 59.999}) {
    for (double step : {1.0, 0.37, 2.5}) {
      const double jLo = std::floor(iso / 3.0 / step), jHi = jLo + 1.0;
      const double j = refineIsoCrossing<double>([&](double s) { return ramp(s * step); }, jLo, jHi, iso);
      EXPECT_NEAR(j * step, iso / 3.0, 1e-4) << "iso " << iso << " step " << step;
    }
  }
  // The same through a rendered isosurface: a flat iso plane x = 10.5, lit head-on, shows
  // the full diffuse colour, and a ray that stops short of it shows nothing.
  Volume volume(Geometry{{33, 9, 9}, {1, 1, 1}, {0, 0, 0}}, VoxelType::Float32);
  for (std::int64_t z = 0; z < 9; ++z)
    for (std::int64_t y = 0; y < 9; ++y)
      for (std::int64_t x = 0; x < 33; ++x) volume.setValue(x, y, z, 3.0 * static_cast<double>(x));
  const TransferFunction tf({{0.0, {1.0, 1.0, 1.0}}}, {{0.0, 1.0}}, 1.0);
  Effects effects;
  effects.mode = RayMode::Isosurface;
  effects.isoValue = 31.5;
  effects.shading.enabled = true;
  effects.shading.ambient = 0.0;
  effects.shading.specular = 0.0;
  effects.shading.diffuse = 1.0;
  const glm::dvec4 hit = referenceImage(volume, orthographicAlongX(4.0, 4.0, 1.0), tf, effects, 0.7, 1, 1).front();
  EXPECT_NEAR(hit.a, 1.0, 1e-12);
  EXPECT_NEAR(hit.r, 1.0, 1e-9);
  effects.clipPlanes.push_back({{10.4, 0.0, 0.0}, {1.0, 0.0, 0.0}});
  const glm::dvec4 miss = referenceImage(volume, orthographicAlongX(4.0, 4.0, 1.0), tf, effects, 0.7, 1, 1).front();
  EXPECT_EQ(miss.a, 0.0);
}

// Root-mean-square difference of two double images (all four channels).
double rmse(const std::vector<glm::dvec4>& a, const std::vector<glm::dvec4>& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const glm::dvec4 d = a[i] - b[i];
    sum += glm::dot(d, d);
  }
  return std::sqrt(sum / (4.0 * static_cast<double>(a.size())));
}

TEST(AnalyticEffects, EmissionAbsorptionConvergesAtFirstOrderAsTheStepHalves) {
  const Volume volume = makeSyntheticVolume("marschner-lobb", {41, 41, 41}, VoxelType::Float32);
  const ValueRange range = computeRange(volume);
  const TransferFunction tf = TransferFunction::ramp(range.min, range.max, 0.3);
  const Camera camera = orbitCamera(volume.geometry(), 30.0, 20.0, 1.0, Projection::Perspective, 30.0);
  const Effects none;
  const auto converged = referenceImage(volume, camera, tf, none, 1.0 / 16.0, 24, 24);
  std::vector<double> errors;
  for (double step : {2.0, 1.0, 0.5, 0.25})
    errors.push_back(rmse(referenceImage(volume, camera, tf, none, step, 24, 24), converged));
  // Observed order log2(e(h) / e(h/2)); a Riemann sum of the emission-absorption integral is first order.
  double orderSum = 0.0;
  for (std::size_t i = 0; i + 1 < errors.size(); ++i) {
    const double order = std::log2(errors[i] / errors[i + 1]);
    EXPECT_GT(order, 0.6) << "from step " << std::ldexp(2.0, -static_cast<int>(i));
    orderSum += order;
  }
  const double meanOrder = orderSum / static_cast<double>(errors.size() - 1);
  EXPECT_GT(meanOrder, 0.8);
  EXPECT_LT(meanOrder, 1.6);
}

TEST(AnalyticEffects, PreIntegrationKeepsAThinPeakAtLargeSteps) {
  const Volume volume = makeSyntheticVolume("marschner-lobb", {41, 41, 41}, VoxelType::Float32);
  const ValueRange range = computeRange(volume);
  const double peak = range.min + 0.6 * (range.max - range.min), width = 0.02 * (range.max - range.min);
  const TransferFunction tf({{range.min, {0.2, 0.5, 1.0}}, {range.max, {1.0, 0.6, 0.2}}},
                            {{range.min, 0.0}, {peak - width, 0.0}, {peak, 0.9}, {peak + width, 0.0}, {range.max, 0.0}},
                            1.0);
  const Camera camera = orbitCamera(volume.geometry(), 30.0, 20.0, 1.0, Projection::Perspective, 30.0);
  const Effects none;
  Effects preIntegrated;
  preIntegrated.preIntegrated = true;
  const auto converged = referenceImage(volume, camera, tf, none, 1.0 / 16.0, 24, 24);
  const double plainError = rmse(referenceImage(volume, camera, tf, none, 2.0, 24, 24), converged);
  const double preError = rmse(referenceImage(volume, camera, tf, preIntegrated, 2.0, 24, 24), converged);
  EXPECT_LT(preError, 0.75 * plainError) << "plain " << plainError << ", pre-integrated " << preError;
}

TEST(AnalyticEffects, PreIntegratedTableOfAConstantSegmentIsThePlainSample) {
  const TransferFunction tf({{0.0, {0.2, 0.4, 0.6}}, {10.0, {0.9, 0.1, 0.3}}}, {{0.0, 0.0}, {10.0, 0.7}}, 2.0);
  const PreIntegratedTable table = buildPreIntegratedTable(tf, 0.8, 2.0, 64);
  for (int i : {0, 17, 63}) {
    const double v = table.lo + i / table.scale;
    const glm::dvec4 entry = table.entries[static_cast<std::size_t>(i) * 64 + i];
    const double alpha = tf.sampleAlpha(v, 0.8, 2.0);
    EXPECT_NEAR(entry.a, alpha, 1e-12);
    EXPECT_NEAR(entry.r, tf.color(v).r * alpha, 1e-12);
  }
  // A rising segment's opacity lies between its two ends' and is the mean's to first order.
  const glm::dvec4 rising = table.entries[10 * 64 + 50];
  EXPECT_GT(rising.a, tf.sampleAlpha(table.lo + 10 / table.scale, 0.8, 2.0));
  EXPECT_LT(rising.a, tf.sampleAlpha(table.lo + 50 / table.scale, 0.8, 2.0));
}

TEST(AnalyticEffects, JitterIsDeterministicAndMovesSamplesLessThanAStep) {
  EXPECT_EQ(jitterFraction(7, 3, 4), jitterFraction(7, 3, 4));
  EXPECT_NE(jitterFraction(7, 3, 4), jitterFraction(8, 3, 4));
  double sum = 0.0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const double u = jitterFraction(1, x, y);
      ASSERT_GE(u, 0.0);
      ASSERT_LT(u, 1.0);
      EXPECT_EQ(static_cast<float>(u), u) << "exact in float";
      sum += u;
    }
  EXPECT_NEAR(sum / 4096.0, 0.5, 0.02);  // uniform on [0, 1)
  // A jittered constant slab keeps Beer-Lambert: only where samples start moves.
  const std::int64_t length = 16;
  Volume volume(Geometry{{length + 1, 9, 9}, {1, 1, 1}, {0, 0, 0}}, VoxelType::Float32);
  for (std::int64_t z = 0; z < 9; ++z)
    for (std::int64_t y = 0; y < 9; ++y)
      for (std::int64_t x = 0; x <= length; ++x) volume.setValue(x, y, z, 1.0);
  const TransferFunction tf({{0.0, {1.0, 1.0, 1.0}}}, {{0.0, 0.1}}, 1.0);
  Effects effects;
  effects.jitterSeed = 42;
  const auto image = referenceImage(volume, orthographicAlongX(4.0, 4.0, 1.0), tf, effects, 0.25, 1, 1);
  // A shifted lattice may take one sample more or fewer inside the slab: at most one sample's
  // alpha (about 0.1 * 0.25 of the light) either way.
  EXPECT_NEAR(1.0 - image.front().a, std::exp(std::log(0.9) * 16.0), 0.1 * 0.25 * 1.1);
}

}  // namespace
}  // namespace vl3
