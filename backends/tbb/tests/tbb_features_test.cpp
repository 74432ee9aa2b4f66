// The TBB backend's approximations and shortcuts: empty-space skipping decided per
// render (a new transfer function never hides data), settable early termination, and its
// SIMD paths (VL3_TBB_ISA), of which AVX-512 must give the AVX2 path's image bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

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

// VL3_TBB_ISA set for one scope, and put back as it was.
class IsaScope {
 public:
  explicit IsaScope(const char* isa) {
    if (const char* old = std::getenv("VL3_TBB_ISA")) old_ = old;
    setenv("VL3_TBB_ISA", isa, 1);
  }
  ~IsaScope() {
    if (old_)
      setenv("VL3_TBB_ISA", old_->c_str(), 1);
    else
      unsetenv("VL3_TBB_ISA");
  }

 private:
  std::optional<std::string> old_;
};

struct PathRender {
  Image image;
  std::string device;
  double samples = 0.0;  // the frame record's count
};

PathRender renderOnPath(const char* isa, const Volume& volume, const Camera& camera, const TransferFunction& tf,
                        double earlyTermination) {
  const IsaScope scope(isa);
  StageTimer timer;
  InProcessBlocks blocks(builtinRegistries(), "tbb", volume, 1, timer);
  Image image = blocks.render(camera, RenderParams{&tf, 1.0, earlyTermination}, 56, 40, timer);
  return {std::move(image), blocks.deviceName(), timer.counter("samples")};
}

// Why this CPU cannot take `isa` ("" when it can).
std::string pathMissing(const char* isa) {
  try {
    const IsaScope probe(isa);
    StageTimer timer;
    InProcessBlocks blocks(builtinRegistries(), "tbb", makeSyntheticVolume("field", {8, 8, 8}, VoxelType::UInt8), 1,
                           timer);
  } catch (const Error& error) {
    return std::string("no ") + isa + " path on this CPU: " + error.what();
  }
  return "";
}

PathRender renderEffectsOnPath(const char* isa, const Volume& volume, const Camera& camera, const TransferFunction& tf,
                               const Effects& effects) {
  const IsaScope scope(isa);
  StageTimer timer;
  InProcessBlocks blocks(builtinRegistries(), "tbb", volume, 1, timer, {}, effects.ghostVoxels(0.8));
  RenderParams params{&tf, 0.8, 0.99};
  params.effects = &effects;
  Image image = blocks.render(camera, params, 56, 40, timer);
  return {std::move(image), blocks.deviceName(), timer.counter("samples")};
}

// The voxel types the SIMD paths gather.
constexpr VoxelType kGatheredTypes[] = {VoxelType::UInt8, VoxelType::Int8, VoxelType::UInt16, VoxelType::Int16,
                                        VoxelType::Float32};

// Marschner-Lobb in `type`; float data with a NaN or an infinity every 97 voxels.
Volume gatheredVolume(const Index3& dims, VoxelType type) {
  Volume volume = makeSyntheticVolume("marschner-lobb", dims, type);
  if (type == VoxelType::Float32) {
    float* voxels = volume.mutableVoxels<float>();
    for (std::int64_t i = 0; i < volume.voxelCount(); i += 97)
      voxels[i] = i % 2 ? std::numeric_limits<float>::quiet_NaN() : std::numeric_limits<float>::infinity();
  }
  return volume;
}

// Every voxel type the paths gather, odd sizes (so gathers reach the data's very end and some
// groups fall back), float data with NaNs and infinities, an opaque transfer function (rays end
// mid-group) and a thin one (rays cross the whole block).
TEST(TbbPaths, Avx512GivesTheAvx2ImageBitForBit) {
  if (const std::string why = pathMissing("avx512"); !why.empty()) GTEST_SKIP() << why;
  // A small block too: there a group's lanes past a ray's end are clamped into the last cells,
  // where 16 lanes fall back to the AVX2 path's groups more often than 8 do.
  for (const Index3 dims : {Index3{37, 29, 43}, Index3{6, 5, 7}})
    for (const VoxelType type : kGatheredTypes) {
      const Volume volume = gatheredVolume(dims, type);
      const ValueRange range = computeRange(volume);
      const TransferFunction thin = TransferFunction::ramp(range.min, range.max, 0.05);
      const TransferFunction opaque = TransferFunction::ramp(range.min, range.max, 0.9);
      // Along the diagonals too: rays that leave by the far corner reach the data's last voxels.
      for (const auto& [azimuth, elevation] : std::vector<std::pair<double, double>>{
               {0, 25}, {33, 25}, {200, 25}, {45, 35}, {135, -35}, {225, 35}, {225, -35}, {315, -35}})
        for (const TransferFunction* tf : {&thin, &opaque}) {
          const Camera camera = orbitCamera(volume.geometry(), azimuth, elevation, 56.0 / 40.0);
          const PathRender wide = renderOnPath("avx512", volume, camera, *tf, 0.99);
          const PathRender narrow = renderOnPath("avx2", volume, camera, *tf, 0.99);
          const std::string what = std::to_string(dims.x) + " wide, " + std::string(voxelTypeName(type)) +
                                   ", azimuth " + std::to_string(azimuth) + ", elevation " + std::to_string(elevation) +
                                   (tf == &thin ? ", thin" : ", opaque");
          EXPECT_EQ(test::compareImages(wide.image, narrow.image).maxAbsFloat, 0.0) << what;
          EXPECT_GT(test::compareImages(wide.image, Image(56, 40)).maxAbsFloat, 0.1) << what << ": nothing rendered";
          EXPECT_EQ(wide.device, "CPU, avx512 path") << what;
          EXPECT_EQ(narrow.device, "CPU, avx2 path") << what;
        }
    }
}

// Shading and clip planes inside the AVX2 march against the scalar effects path (the same float
// rules in other rounding): every gradient rule, every gathered voxel type, odd sizes whose last
// groups fall back to scalar code, a whole and a fractional shininess (powers by squaring, or pow
// per lane), clip planes with and without shading, and more lights than the march takes (then the
// scalar path runs, and says so).
TEST(TbbPaths, ShadingAndClippingInTheMarchAreTheScalarPaths) {
  if (const std::string why = pathMissing("avx2"); !why.empty()) GTEST_SKIP() << why;
  for (const Index3 dims : {Index3{37, 29, 43}, Index3{6, 5, 7}})
    for (const VoxelType type : {VoxelType::UInt8, VoxelType::Int16, VoxelType::Float32}) {
      const Volume volume = makeSyntheticVolume("marschner-lobb", dims, type);
      const ValueRange range = computeRange(volume);
      const TransferFunction tf = TransferFunction::ramp(range.min, range.max, 0.2);
      const Camera camera = orbitCamera(volume.geometry(), 225, -35, 56.0 / 40.0);
      for (const GradientMethod method :
           {GradientMethod::Central, GradientMethod::Precomputed, GradientMethod::Trilinear})
        for (const double shininess : {24.0, 7.5})
          for (const std::size_t lights : {std::size_t{2}, std::size_t{9}}) {
            Effects effects;
            effects.shading.enabled = true;
            effects.shading.gradient = method;
            effects.shading.shininess = shininess;
            effects.shading.specular = 0.5;
            effects.shading.lights.assign(lights, Light{{1.0, 2.0, -0.5}, 0.3});
            effects.shading.lights[0] = Light{};
            // Every other case cuts the volume by a plane too.
            if (shininess == 24.0) effects.clipPlanes = {ClipPlane{glm::dvec3(dims) / 2.0, {1.0, 0.4, 0.0}}};
            const PathRender march = renderEffectsOnPath("avx2", volume, camera, tf, effects);
            const PathRender scalar = renderEffectsOnPath("scalar", volume, camera, tf, effects);
            const std::string what = std::to_string(dims.x) + " wide, " + std::string(voxelTypeName(type)) + ", " +
                                     gradientMethodName(method) + ", shininess " + std::to_string(shininess) + ", " +
                                     std::to_string(lights) + " lights, " + effects.variantName();
            EXPECT_LT(test::compareImages(march.image, scalar.image).maxAbsFloat, 2e-5) << what;
            EXPECT_GT(test::compareImages(march.image, Image(56, 40)).maxAbsFloat, 0.05) << what << ": nothing";
            EXPECT_EQ(march.device, lights <= 8 ? "CPU, avx2 path" : "CPU, scalar path") << what;
          }
      Effects clipOnly;  // clip planes alone run in the march as well
      clipOnly.clipPlanes = {ClipPlane{glm::dvec3(dims) / 2.0, {1.0, 0.4, 0.0}},
                             ClipPlane{glm::dvec3(dims) / 3.0, {0.0, 0.0, -1.0}}};
      const PathRender march = renderEffectsOnPath("avx2", volume, camera, tf, clipOnly);
      const PathRender scalar = renderEffectsOnPath("scalar", volume, camera, tf, clipOnly);
      EXPECT_LT(test::compareImages(march.image, scalar.image).maxAbsFloat, 2e-5) << voxelTypeName(type) << " clip";
      EXPECT_EQ(march.device, "CPU, avx2 path");
    }
}

// Pre-integration inside the AVX2 march against the scalar effects path: alone, under a clip
// plane and shaded, on odd sizes whose last groups fall back to scalar code, and on float data
// with NaNs (whose neighbours hold their own value). The march samples each neighbour once, where
// the scalar path samples it again for every sample beside it.
TEST(TbbPaths, PreIntegrationInTheMarchIsTheScalarPath) {
  if (const std::string why = pathMissing("avx2"); !why.empty()) GTEST_SKIP() << why;
  for (const Index3 dims : {Index3{37, 29, 43}, Index3{6, 5, 7}})
    for (const VoxelType type : {VoxelType::UInt8, VoxelType::Int16, VoxelType::Float32}) {
      Volume volume = makeSyntheticVolume("marschner-lobb", dims, type);
      if (type == VoxelType::Float32)
        for (std::int64_t i = 0; i < volume.voxelCount(); i += 89) volume.mutableVoxels<float>()[i] = std::nanf("");
      const ValueRange range = computeRange(volume);
      const TransferFunction tf = test::narrowPeak(range);
      for (const auto& [azimuth, elevation] : std::vector<std::pair<double, double>>{{225, -35}, {33, 25}}) {
        const Camera camera = orbitCamera(volume.geometry(), azimuth, elevation, 56.0 / 40.0);
        Effects preint;
        preint.preIntegrated = true;
        Effects clipped = preint;
        clipped.clipPlanes = {ClipPlane{glm::dvec3(dims) / 2.0, {1.0, 0.4, 0.0}}};
        Effects shaded = preint;
        shaded.shading.enabled = true;
        shaded.shading.gradient = GradientMethod::Trilinear;
        for (const Effects* effects : {&preint, &clipped, &shaded}) {
          const PathRender march = renderEffectsOnPath("avx2", volume, camera, tf, *effects);
          const PathRender scalar = renderEffectsOnPath("scalar", volume, camera, tf, *effects);
          const std::string what = std::to_string(dims.x) + " wide, " + std::string(voxelTypeName(type)) +
                                   ", azimuth " + std::to_string(azimuth) + ", " + effects->variantName();
          EXPECT_LT(test::compareImages(march.image, scalar.image).maxAbsFloat, 2e-5) << what;
          EXPECT_GT(test::compareImages(march.image, Image(56, 40)).maxAbsFloat, 0.05) << what << ": nothing";
          EXPECT_EQ(march.device, "CPU, avx2 path") << what;
        }
      }
    }
}

// The maximum and the iso crossing in the AVX2 march against the scalar path's, on the same odd
// sizes and types, with and without a clip plane (clipped samples neither count nor cross), and
// the samples each path counts.
TEST(TbbPaths, MaximumAndIsoCrossingInTheMarchAreTheScalarPaths) {
  if (const std::string why = pathMissing("avx2"); !why.empty()) GTEST_SKIP() << why;
  for (const Index3 dims : {Index3{37, 29, 43}, Index3{6, 5, 7}})
    for (const VoxelType type : {VoxelType::UInt8, VoxelType::Int16, VoxelType::Float32}) {
      Volume volume = makeSyntheticVolume("marschner-lobb", dims, type);
      if (type == VoxelType::Float32) volume.mutableVoxels<float>()[volume.voxelCount() / 2] = std::nanf("");
      const ValueRange range = computeRange(volume);
      const TransferFunction tf = TransferFunction::ramp(range.min, range.max, 0.5);
      const Camera camera = orbitCamera(volume.geometry(), 135, -35, 56.0 / 40.0);
      Effects mip;
      mip.mode = RayMode::MaximumIntensity;
      Effects clipped = mip;
      clipped.clipPlanes = {ClipPlane{glm::dvec3(dims) / 2.0, {1.0, 0.0, 0.0}}};
      Effects iso;
      iso.mode = RayMode::Isosurface;
      iso.isoValue = 0.5 * (range.min + range.max);
      Effects isoShaded = iso;
      isoShaded.shading.enabled = true;
      Effects isoClipped = iso;
      isoClipped.clipPlanes = clipped.clipPlanes;
      for (const Effects* effects : {&mip, &clipped, &iso, &isoShaded, &isoClipped}) {
        const PathRender march = renderEffectsOnPath("avx2", volume, camera, tf, *effects);
        const PathRender scalar = renderEffectsOnPath("scalar", volume, camera, tf, *effects);
        const std::string what =
            std::to_string(dims.x) + " wide, " + std::string(voxelTypeName(type)) + ", " + effects->variantName();
        EXPECT_LT(test::compareImages(march.image, scalar.image).maxAbsFloat, 2e-5) << what;
        EXPECT_GT(test::compareImages(march.image, Image(56, 40)).maxAbsFloat, 0.05) << what << ": nothing";
        EXPECT_EQ(march.device, "CPU, avx2 path") << what;
        EXPECT_EQ(march.samples, scalar.samples) << what;
      }
    }
}

// The effects in 16 lanes against the AVX2 march's 8, bit for bit, with the same sample counts:
// the maximum, the iso crossing, shading by every gradient rule with a whole and a fractional
// shininess, and clip planes alone and under shading; every gathered voxel type, odd sizes whose
// last groups fall back (to the AVX2 path's groups, then scalar code), float data with NaNs and
// infinities, several views. Pre-integration stays on the AVX2 march, and says so.
TEST(TbbPaths, EffectsOnAvx512AreTheAvx2Paths) {
  if (const std::string why = pathMissing("avx512"); !why.empty()) GTEST_SKIP() << why;
  for (const Index3 dims : {Index3{37, 29, 43}, Index3{6, 5, 7}})
    for (const VoxelType type : kGatheredTypes) {
      const Volume volume = gatheredVolume(dims, type);
      const ValueRange range = computeRange(volume);
      const TransferFunction tf = TransferFunction::ramp(range.min, range.max, 0.5);
      const std::vector<ClipPlane> plane = {ClipPlane{glm::dvec3(dims) / 2.0, {1.0, 0.3, 0.0}}};
      std::vector<Effects> cases(2);
      cases[0].mode = RayMode::MaximumIntensity;
      cases[1].mode = RayMode::Isosurface;
      cases[1].isoValue = 0.5 * (range.min + range.max);
      for (const GradientMethod method :
           {GradientMethod::Central, GradientMethod::Precomputed, GradientMethod::Trilinear})
        for (const double shininess : {24.0, 7.5}) {
          Effects shaded;
          shaded.shading.enabled = true;
          shaded.shading.gradient = method;
          shaded.shading.shininess = shininess;
          shaded.shading.specular = 0.5;
          shaded.shading.lights = {Light{}, Light{{1.0, 2.0, -0.5}, 0.3}};
          cases.push_back(shaded);
        }
      cases.emplace_back();  // clip planes alone (added below)
      Effects preint;
      preint.preIntegrated = true;
      cases.push_back(preint);
      for (Effects effects : cases)
        for (const bool clip : {false, true})
          for (const auto& [azimuth, elevation] :
               std::vector<std::pair<double, double>>{{33, 25}, {135, -35}, {225, 35}, {315, -35}}) {
            effects.clipPlanes = clip ? plane : std::vector<ClipPlane>{};
            if (!effects.actsOnSamples()) continue;  // the plain path: Avx512GivesTheAvx2ImageBitForBit
            const Camera camera = orbitCamera(volume.geometry(), azimuth, elevation, 56.0 / 40.0);
            const PathRender wide = renderEffectsOnPath("avx512", volume, camera, tf, effects);
            const PathRender narrow = renderEffectsOnPath("avx2", volume, camera, tf, effects);
            const std::string what = std::to_string(dims.x) + " wide, " + std::string(voxelTypeName(type)) + ", " +
                                     effects.variantName() + ", azimuth " + std::to_string(azimuth);
            EXPECT_EQ(test::compareImages(wide.image, narrow.image).maxAbsFloat, 0.0) << what;
            EXPECT_GT(test::compareImages(wide.image, Image(56, 40)).maxAbsFloat, 0.05) << what << ": nothing";
            EXPECT_EQ(wide.samples, narrow.samples) << what;
            EXPECT_EQ(wide.device, effects.preIntegrated ? "CPU, avx2 path" : "CPU, avx512 path") << what;
            EXPECT_EQ(narrow.device, "CPU, avx2 path") << what;
          }
    }
}

TEST(TbbPaths, ThePathTakenIsReportedAndAnUnknownOneRefused) {
  const Volume bytes = makeSyntheticVolume("field", {16, 16, 16}, VoxelType::UInt8);
  const Volume ints = makeSyntheticVolume("field", {16, 16, 16}, VoxelType::Int32);
  const Camera camera = orbitCamera(bytes.geometry(), 30, 20, 56.0 / 40.0);
  const TransferFunction tf = TransferFunction::ramp(0, 255, 0.3);
  EXPECT_EQ(renderOnPath("scalar", bytes, camera, tf, 0.99).device, "CPU, scalar path");
  const ValueRange range = computeRange(ints);
  const TransferFunction intTf = TransferFunction::ramp(range.min, range.max, 0.3);
  EXPECT_EQ(renderOnPath("avx2", ints, camera, intTf, 0.99).device, "CPU, scalar path") << "32-bit integers";
  test::expectErrorMentioning([&] { renderOnPath("avx1024", bytes, camera, tf, 0.99); },
                              {"VL3_TBB_ISA", "avx1024", "avx512, avx2 or scalar"});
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
