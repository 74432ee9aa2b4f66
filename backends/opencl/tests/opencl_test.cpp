// The opencl backend beyond conformance: bricking equals the unbricked image, refusals
// name sizes and limits, kernel variants are cached, device choice, timings, counters.
#include <gtest/gtest.h>
#include <unistd.h>

#include "test_support.hpp"
#include "vl3/loaders/synthetic.hpp"

namespace vl3 {
namespace {

class Opencl : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::requireBackend("opencl")) GTEST_SKIP() << "opencl unavailable";
  }

  using Frame = test::TimedFrame;
  static Frame render(const Volume& volume, const Camera& camera, const TransferFunction& tf, double early = 0.999,
                      Interpolation interpolation = Interpolation::Exact, const BackendOptions& options = {}) {
    return test::renderTimed("opencl", volume, camera, tf, early, interpolation, options);
  }
  static Volume volume() { return test::deviceTestVolume({64, 60, 50}); }
  static TransferFunction tf() { return test::deviceTestRamp(); }
};

TEST_F(Opencl, BrickedRendersEqualTheUnbrickedOnes) {
  const Volume v = volume();
  for (const auto interpolation : {Interpolation::Exact, Interpolation::Filtered})
    for (const double early : {1.0, 0.99})
      for (const auto& [name, camera] : test::standardCameras(v.geometry())) {
        const std::string what = name + ", " + interpolationName(interpolation) + ", early " + std::to_string(early);
        const Frame whole = render(v, camera, tf(), early, interpolation);
        ASSERT_EQ(whole.timer.counter("bricks"), 1.0) << what;
        // A fifth of the block per allocation (more than the 72 x 64 image needs), and 3D
        // images of at most 16 voxels a side.
        test::ScopedEnvironment alloc("VL3_CL_MAX_ALLOC_BYTES", std::to_string(v.byteSize() / 5));
        test::ScopedEnvironment side("VL3_CL_MAX_IMAGE_SIDE", "16");
        const Frame bricked = render(v, camera, tf(), early, interpolation);
        EXPECT_GE(bricked.timer.counter("bricks"), 5.0) << what;
        EXPECT_LE(test::compareImages(whole.image, bricked.image).maxAbsFloat, 1e-5) << what;
      }
}

TEST_F(Opencl, RefusesABlockLargerThanTheDeviceWithSizesAndLimits) {
  test::ScopedEnvironment memory("VL3_CL_GLOBAL_MEM_BYTES", "20000");
  const Volume v = volume();
  test::expectErrorMentioning([&] { render(v, orbitCamera(v.geometry(), 30, 20, 1.0), tf()); },
                              {"64 x 60 x 50", "does not fit", "MiB", "platform 0 device"});
}

TEST_F(Opencl, RefusesAnImageLargerThanTheLargestAllocation) {
  test::ScopedEnvironment alloc("VL3_CL_MAX_ALLOC_BYTES", "60000");  // 72 x 64 float RGBA is 73728 bytes
  const Volume v = makeSyntheticVolume("marschner-lobb", {16, 16, 16}, VoxelType::UInt8);
  test::expectErrorMentioning(
      [&] { render(v, orbitCamera(v.geometry(), 30, 20, 1.0), TransferFunction::ramp(0, 255)); },
      {"largest allocation"});
}

TEST_F(Opencl, KernelVariantsAreBuiltOncePerFeatureSet) {
  // A define no other test uses makes this test's variants new to the process.
  test::ScopedEnvironment unique("VL3_CL_BUILD_OPTIONS", "-DVL3_TEST_RUN=" + std::to_string(::getpid()));
  const Volume v = volume();
  const Camera camera = orbitCamera(v.geometry(), 30, 20, 1.0);
  const TransferFunction ramp = tf();
  StageTimer setup;
  InProcessBlocks renderer(builtinRegistries(), "opencl", v, 1, setup);
  const RenderParams params{&ramp, 1.0, 0.999};
  StageTimer first, second, third;
  renderer.render(camera, params, 32, 32, first);
  renderer.render(camera, params, 32, 32, second);
  EXPECT_EQ(first.counter("kernel_builds"), 1.0);
  EXPECT_EQ(second.counter("kernel_builds"), 0.0) << "a second frame must not rebuild";
  // Another renderer on the same device shares the cache; a new feature set builds once.
  InProcessBlocks other(builtinRegistries(), "opencl", v, 1, setup);
  other.render(camera, params, 32, 32, third);
  EXPECT_EQ(third.counter("kernel_builds"), 0.0);
  StageTimer filtered, filteredAgain;
  const RenderParams filtering{&ramp, 1.0, 0.999, 0, Interpolation::Filtered};
  other.render(camera, filtering, 32, 32, filtered);
  other.render(camera, filtering, 32, 32, filteredAgain);
  EXPECT_EQ(filtered.counter("kernel_builds"), 1.0);
  EXPECT_EQ(filteredAgain.counter("kernel_builds"), 0.0);
}

TEST_F(Opencl, BuildFailuresCarryTheCompilerLog) {
  // A later -D wins: the kernel then names a type that does not exist.
  test::ScopedEnvironment broken("VL3_CL_BUILD_OPTIONS", "-DVL3_VOXEL=vl3_no_such_type");
  const Volume v = volume();
  // The driver's own message, naming the kernel file's line.
  test::expectErrorMentioning(
      [&] { render(v, orbitCamera(v.geometry(), 30, 20, 1.0), tf()); },
      {"kernel build failed", "compiler log", "unknown type name 'vl3_no_such_type'", "raycast.cl:"});
}

TEST_F(Opencl, StagesAndDeviceDurationsAreRecorded) {
  const Volume v = volume();
  const Frame frame = render(v, orbitCamera(v.geometry(), 30, 20, 1.0), tf());
  for (const auto stage : {stage::upload, stage::render, stage::readback})
    EXPECT_GT(frame.timer.seconds(stage), 0.0) << stage;
  for (const char* counter : {"device_upload_s", "device_render_s", "device_readback_s"}) {
    EXPECT_TRUE(frame.timer.counters().count(counter)) << counter;
    EXPECT_GT(frame.timer.counter(counter), 0.0) << counter;
  }
  EXPECT_EQ(frame.timer.counter("rays"), 72.0 * 64.0);
}

TEST_F(Opencl, TakesExactlyTheSamplesTbbTakes) {
  std::string whyNot;
  const auto* tbb = builtinRegistries().backends.find("tbb");
  if (!tbb || !tbb->available(whyNot)) GTEST_SKIP() << "tbb unavailable: " << whyNot;
  const Volume v = volume();
  for (const auto& transfer : {tf(), test::deviceTestOpaqueStep()})
    for (const auto& [name, camera] : test::standardCameras(v.geometry())) {
      StageTimer clTimer, tbbTimer;
      InProcessBlocks cl(builtinRegistries(), "opencl", v, 1, clTimer);
      InProcessBlocks cpu(builtinRegistries(), "tbb", v, 1, tbbTimer);
      const RenderParams params{&transfer, 0.7, 1.0};
      cl.render(camera, params, 48, 40, clTimer);
      cpu.render(camera, params, 48, 40, tbbTimer);
      EXPECT_GT(clTimer.counter("samples"), 0.0) << name;
      EXPECT_EQ(clTimer.counter("samples"), tbbTimer.counter("samples")) << name;
      EXPECT_EQ(clTimer.counter("macrocells_skipped"), tbbTimer.counter("macrocells_skipped")) << name;
    }
}

TEST_F(Opencl, SkippingEmptySpaceChangesNothingButTheWork) {
  // A later -D wins.
  test::expectSkippingChangesNothingButTheWork("opencl", "VL3_CL_BUILD_OPTIONS", "-DVL3_SKIP_EMPTY=0");
}

// On CPU devices emission-absorption with effects runs eight samples at once (marchEffects8):
// against the one-at-a-time kernel (VL3_LANES=1, the GPUs' path) on the same device, it takes
// the same samples and colours, bit for bit where it repeats the same operations and within
// the lighting's rounding where light8 lights in lanes. A narrow peak in the transfer function
// makes pre-integration's segments differ from plain samples (and its two neighbours from each
// other); the float volume has NaNs, which pre-integrated neighbours must hold their own value for.
TEST_F(Opencl, EffectsInEightLanesAreTheOneAtATimeKernels) {
  for (const VoxelType type : {VoxelType::UInt8, VoxelType::Float32}) {
    Volume v = makeSyntheticVolume("marschner-lobb", {37, 29, 43}, type);
    if (type == VoxelType::Float32)
      for (std::int64_t i = 0; i < v.voxelCount(); i += 89) v.mutableVoxels<float>()[i] = std::nanf("");
    const ValueRange range = computeRange(v);
    const TransferFunction peak = test::narrowPeak(range);
    const glm::dvec3 centre = glm::dvec3(v.dims()) / 2.0;
    std::vector<std::pair<std::string, Effects>> cases;
    Effects preint;
    preint.preIntegrated = true;
    cases.emplace_back("preint", preint);
    Effects clipJitter;
    clipJitter.clipPlanes = {ClipPlane{centre, {1.0, 0.4, 0.0}}};
    clipJitter.jitterSeed = 7;
    cases.emplace_back("clip+jitter", clipJitter);
    for (const GradientMethod method :
         {GradientMethod::Central, GradientMethod::Precomputed, GradientMethod::Trilinear}) {
      Effects shade;
      shade.shading.enabled = true;
      shade.shading.gradient = method;
      shade.shading.lights = {Light{}, Light{{1.0, 2.0, -0.5}, 0.4}};
      cases.emplace_back(std::string("shade (") + gradientMethodName(method) + ")", shade);
    }
    Effects all = cases.back().second;
    all.preIntegrated = true;
    all.clipPlanes = clipJitter.clipPlanes;
    cases.emplace_back("shade+clip+preint", all);
    const Camera camera = orbitCamera(v.geometry(), 225, -35, 1.0);
    for (const auto& [name, effects] : cases) {
      // Each case builds two kernels (seconds each on PoCL): the float volume takes those
      // that read neighbours, the uint8 one the rest.
      if ((type == VoxelType::Float32) != effects.preIntegrated) continue;
      const Image lanes = test::renderWithEffects("opencl", v, camera, peak, effects, 56, 40, 0.8);
      test::ScopedEnvironment oneAtATime("VL3_CL_BUILD_OPTIONS", "-DVL3_LANES=1");
      const Image single = test::renderWithEffects("opencl", v, camera, peak, effects, 56, 40, 0.8);
      const std::string what = std::string(voxelTypeName(type)) + " " + name;
      EXPECT_GT(test::compareImages(lanes, Image(56, 40)).maxAbsFloat, 0.05) << what << ": nothing rendered";
      EXPECT_LE(test::compareImages(lanes, single).maxAbsFloat, effects.shading.enabled ? 2e-5 : 0.0) << what;
    }
  }
}

TEST_F(Opencl, EveryVoxelTypeMatchesTheReference) {
  for (const auto type : {VoxelType::UInt8, VoxelType::Int8, VoxelType::UInt16, VoxelType::Int16, VoxelType::UInt32,
                          VoxelType::Int32, VoxelType::Float32, VoxelType::Float64}) {
    const Volume v = makeSyntheticVolume("marschner-lobb", {24, 24, 24}, type);
    const ValueRange range = computeRange(v);
    const TransferFunction ramp = TransferFunction::ramp(range.min, range.max, 0.5);
    const Camera camera = orbitCamera(v.geometry(), 35, 25, 1.0);
    const Image expected = test::renderVolume("reference", v, camera, ramp, 64, 64);
    for (const auto interpolation : {Interpolation::Exact, Interpolation::Filtered}) {
      const Image actual = test::renderVolume("opencl", v, camera, ramp, 64, 64, 1.0, 1, 0.999, interpolation);
      const auto diff = test::compareImages(expected, actual);
      EXPECT_LE(diff.maxAbs8, interpolation == Interpolation::Exact ? 2.0 : 6.0)
          << voxelTypeName(type) << " " << interpolationName(interpolation);
    }
  }
}

TEST_F(Opencl, DeviceChoiceByIndexAndNameAndClearErrors) {
  const Volume v = makeSyntheticVolume("marschner-lobb", {8, 8, 8}, VoxelType::UInt8);
  StageTimer timer;
  auto devices = [](const std::string& platform, const std::string& device) {
    BackendOptions options;
    options.set("cl_platform", platform);
    options.set("cl_device", device);
    return options;
  };
  InProcessBlocks byIndex(builtinRegistries(), "opencl", v, 1, timer, devices("0", "0"));
  EXPECT_EQ(byIndex.deviceName().rfind("platform 0 device 0: ", 0), 0u) << byIndex.deviceName();
  // A piece of the device's own name, in another case, picks it too.
  const std::string label = byIndex.deviceName();
  const std::string name = label.substr(label.find(": ") + 2, 4);
  std::string upper = name;
  for (auto& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  InProcessBlocks byName(builtinRegistries(), "opencl", v, 1, timer, devices("", upper));
  EXPECT_EQ(byName.deviceName(), label);
  for (const BackendOptions& wrong : {devices("", "no-such-device-xyz"), devices("99", "")}) {
    // The error lists the devices found.
    test::expectErrorMentioning([&] { InProcessBlocks missing(builtinRegistries(), "opencl", v, 1, timer, wrong); },
                                {"no OpenCL device matches", label});
  }
}

}  // namespace
}  // namespace vl3
