// The glsl backend beyond conformance: both context providers, their failures, bricks
// equal to the whole, refusals, shader cache and compile logs, and the GL blend engine.
#include <gtest/gtest.h>

#include <random>

#include "gl_blend_engine.hpp"
#include "gl_context.hpp"
#include "test_support.hpp"
#include "vl3/io.hpp"
#include "vl3/loaders/synthetic.hpp"

namespace vl3 {
namespace {

class Glsl : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::requireBackend("glsl")) GTEST_SKIP() << "glsl unavailable";
  }

  using Frame = test::TimedFrame;
  static Frame render(const Volume& volume, const Camera& camera, const TransferFunction& tf, double early = 0.999,
                      Interpolation interpolation = Interpolation::Exact, const std::string& context = "auto") {
    BackendOptions options;
    options.set("gl_context", context);
    return test::renderTimed("glsl", volume, camera, tf, early, interpolation, options);
  }
  static Volume volume() { return test::deviceTestVolume({40, 36, 33}); }
  static TransferFunction tf() { return test::deviceTestRamp(); }
};

TEST_F(Glsl, BothContextProvidersRenderTheSameImage) {
  const Volume v = volume();
  const Camera camera = orbitCamera(v.geometry(), 30, 20, 1.0);
  const Frame osmesa = render(v, camera, tf(), 0.999, Interpolation::Exact, "osmesa");
  const Frame egl = render(v, camera, tf(), 0.999, Interpolation::Exact, "egl");
  EXPECT_EQ(test::compareImages(osmesa.image, egl.image).maxAbsFloat, 0.0);
  EXPECT_GT(osmesa.timer.counter("samples"), 0.0);
}

TEST_F(Glsl, ContextFailuresSayWhatWasTried) {
  test::expectErrorMentioning([] { glsl::makeContext("vulkan"); }, {"expected osmesa, egl or auto"});
  // No EGL vendor library for libglvnd to load: EGL fails with its reason, auto falls
  // back to OSMesa.
  const test::CommandResult egl =
      test::runCommand("__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json " + std::string(VL3_BINARY) +
                       " render --input synthetic:marschner-lobb:16 --backend glsl --gl-context egl --out " +
                       test::temporaryPath("never_egl.png"));
  EXPECT_EQ(egl.exitCode, 1);
  EXPECT_NE(egl.err.find("tried egl:"), std::string::npos) << egl.err;
  const std::string timings = test::temporaryPath("fallback.timings.json");
  const test::CommandResult fallback =
      test::runCommand("__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json " + std::string(VL3_BINARY) +
                       " render --input synthetic:marschner-lobb:16 --backend glsl --quiet --out " +
                       test::temporaryPath("fallback.png") + " --timings " + timings);
  ASSERT_EQ(fallback.exitCode, 0) << fallback.err;
  EXPECT_NE(readTextFile(timings).find("via osmesa"), std::string::npos);
}

TEST_F(Glsl, BrickedRendersEqualTheUnbrickedOnes) {
  const Volume v = volume();
  for (const auto interpolation : {Interpolation::Exact, Interpolation::Filtered})
    for (const auto& [name, camera] : test::standardCameras(v.geometry())) {
      const Frame whole = render(v, camera, tf(), 1.0, interpolation);
      test::ScopedEnvironment side("VL3_GL_MAX_TEXTURE_SIDE", "16");
      const Frame bricked = render(v, camera, tf(), 1.0, interpolation);
      EXPECT_GE(bricked.timer.counter("bricks"), 8.0) << name;
      // Bricks blend under one another in float: rounding, no more.
      EXPECT_LE(test::compareImages(whole.image, bricked.image).maxAbsFloat, 1e-5)
          << name << " " << interpolationName(interpolation);
    }
}

TEST_F(Glsl, RefusesABlockLargerThanTheDevice) {
  test::ScopedEnvironment memory("VL3_GL_MEMORY_BYTES", "20000");
  const Volume v = volume();
  test::expectErrorMentioning([&] { render(v, orbitCamera(v.geometry(), 30, 20, 1.0), tf()); },
                              {"glsl on", "40 x 36 x 33", "does not fit", "MiB"});
}

TEST_F(Glsl, ShadersAreCompiledOncePerVariant) {
  const Volume v = volume();
  const TransferFunction ramp = tf();
  const Camera camera = orbitCamera(v.geometry(), 30, 20, 1.0);
  StageTimer setup, first, second, filtered;
  InProcessBlocks renderer(builtinRegistries(), "glsl", v, 1, setup);
  renderer.render(camera, RenderParams{&ramp, 1.0, 0.999}, 32, 32, first);
  renderer.render(camera, RenderParams{&ramp, 1.0, 0.999}, 32, 32, second);
  renderer.render(camera, RenderParams{&ramp, 1.0, 0.999, 0, Interpolation::Filtered}, 32, 32, filtered);
  EXPECT_EQ(first.counter("shader_builds"), 1.0);
  EXPECT_EQ(second.counter("shader_builds"), 0.0);
  EXPECT_EQ(filtered.counter("shader_builds"), 1.0);
  EXPECT_GT(first.counter("device_render_s"), 0.0) << "GL_TIME_ELAPSED is recorded";
}

TEST_F(Glsl, CompileErrorsCarryTheDriverLogAndLine) {
  test::ScopedEnvironment broken("VL3_GL_DEFINES", "#define texelFetch vl3_no_such_function");
  const Volume v = volume();
  // The driver's message, and the legend of the numbered sources.
  test::expectErrorMentioning([&] { render(v, orbitCamera(v.geometry(), 30, 20, 1.0), tf()); },
                              {"compiling raycast.frag failed", "vl3_no_such_function", "2: raycast.frag"});
}

TEST_F(Glsl, TakesExactlyTheSamplesTbbTakes) {
  if (!test::requireBackend("tbb")) GTEST_SKIP() << "tbb unavailable";
  const Volume v = volume();
  // The opaque scene stops rays at 99% opacity: without a threshold they run until the
  // transmittance is exactly 0, and llvmpipe (like GPUs) flushes denormals to zero
  // sooner than the CPU does, which changes the count but not the image.
  for (const auto& [transfer, early] : {std::pair{tf(), 1.0}, std::pair{test::deviceTestOpaqueStep(), 0.99}})
    for (const auto& [name, camera] : test::standardCameras(v.geometry())) {
      StageTimer glTimer, tbbTimer;
      InProcessBlocks gl(builtinRegistries(), "glsl", v, 1, glTimer);
      InProcessBlocks cpu(builtinRegistries(), "tbb", v, 1, tbbTimer);
      gl.render(camera, RenderParams{&transfer, 0.7, early}, 48, 40, glTimer);
      cpu.render(camera, RenderParams{&transfer, 0.7, early}, 48, 40, tbbTimer);
      EXPECT_EQ(glTimer.counter("samples"), tbbTimer.counter("samples")) << name;
      EXPECT_EQ(glTimer.counter("macrocells_skipped"), tbbTimer.counter("macrocells_skipped")) << name;
    }
}

TEST_F(Glsl, SkippingEmptySpaceChangesNothingButTheWork) {
  // The prelude's extra lines come last.
  test::expectSkippingChangesNothingButTheWork("glsl", "VL3_GL_DEFINES",
                                               "#undef VL3_SKIP_EMPTY\n#define VL3_SKIP_EMPTY 0");
}

// Random premultiplied layers, with fully transparent and fully opaque pixels among them.
std::vector<std::vector<Rgba>> randomLayers(int count, std::size_t pixels, std::mt19937& random) {
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<std::vector<Rgba>> layers(static_cast<std::size_t>(count), std::vector<Rgba>(pixels));
  for (auto& layer : layers)
    for (auto& p : layer) {
      const float pick = unit(random);
      const float a = pick < 0.1f ? 0.0f : (pick > 0.95f ? 1.0f : unit(random));
      p = Rgba(unit(random) * a, unit(random) * a, unit(random) * a, a);
    }
  return layers;
}

TEST_F(Glsl, BlendEngineMatchesCoreOver) {
  glsl::GlBlendEngine engine{BackendOptions{}};
  CpuBlendEngine cpu;
  std::mt19937 random(1234);
  const int width = 37, height = 23;
  for (const int count : {2, 3, 5, 8, 16, 33, 64}) {
    const auto layers = randomLayers(count, static_cast<std::size_t>(width * height), random);
    StageTimer glTimer, cpuTimer;
    std::vector<PixelSpan> spans;
    for (const auto& layer : layers) spans.push_back({layer.data(), layer.size()});
    std::vector<Rgba> expected(layers.front().size()), actual(layers.front().size());
    cpu.blendInOrder(spans, width, expected.data(), cpuTimer);
    engine.blendInOrder(spans, width, actual.data(), glTimer);
    ASSERT_EQ(actual.size(), expected.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < actual.size(); ++i)
      for (int c = 0; c < 4; ++c) worst = std::max(worst, double(std::abs(actual[i][c] - expected[i][c])));
    EXPECT_LE(worst, 1.0 / 255.0) << count << " layers";
    for (const auto stage : {stage::compositeUpload, stage::blend, stage::compositeReadback})
      EXPECT_GT(glTimer.seconds(stage), 0.0) << stage;
  }
}

}  // namespace
}  // namespace vl3
