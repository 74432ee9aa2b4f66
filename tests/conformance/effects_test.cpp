// Effects on every backend against the reference within the conformance budget, split
// into blocks as well as whole; backends that do not render effects refuse by name.
#include <gtest/gtest.h>

#include "budgets.hpp"
#include "test_support.hpp"
#include "vl3/render/backend_support.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {
namespace {

struct NamedEffects {
  std::string name;
  Effects effects;
};

std::vector<NamedEffects> effectCases(const Geometry& geometry) {
  const glm::dvec3 centre = geometry.origin + 0.5 * glm::dvec3(geometry.dims - Index3(1)) * geometry.spacing;
  std::vector<NamedEffects> cases;
  Effects shade;
  shade.shading.enabled = true;
  shade.shading.gradientThreshold = 50.0;
  shade.shading.lights = {Light{{0.0, 0.0, 0.0}, 0.6}, Light{{1.0, 2.0, -0.5}, 0.5}};
  shade.shading.gradient = GradientMethod::Central;
  cases.push_back({"shade", shade});
  for (const GradientMethod method : {GradientMethod::Precomputed, GradientMethod::Trilinear}) {
    Effects other = shade;
    other.shading.gradient = method;
    cases.push_back({std::string("shade (") + gradientMethodName(method) + ")", other});
  }
  Effects mip;
  mip.mode = RayMode::MaximumIntensity;
  cases.push_back({"mip", mip});
  Effects iso;
  iso.mode = RayMode::Isosurface;
  iso.isoValue = 33000.0;
  iso.shading.enabled = true;
  iso.shading.gradient = GradientMethod::Central;
  cases.push_back({"iso", iso});
  Effects isoTrilinear = iso;
  isoTrilinear.shading.gradient = GradientMethod::Trilinear;
  cases.push_back({"iso (trilinear)", isoTrilinear});
  Effects clip;
  clip.clipPlanes = {ClipPlane{centre, {1.0, 0.3, 0.0}}, ClipPlane{centre + glm::dvec3(0, 0, 8), {0.0, 0.0, 1.0}}};
  cases.push_back({"clip", clip});
  Effects shadeClip = shade;  // without pre-integration: the CPU devices' eight-sample march
  shadeClip.clipPlanes = clip.clipPlanes;
  shadeClip.shading.gradient = GradientMethod::Trilinear;
  cases.push_back({"shade (trilinear)+clip", shadeClip});
  Effects jitter;
  jitter.jitterSeed = 1234;
  cases.push_back({"jitter", jitter});
  Effects preint;
  preint.preIntegrated = true;
  cases.push_back({"preint", preint});
  Effects all = shade;
  all.clipPlanes = clip.clipPlanes;
  all.jitterSeed = 99;
  all.preIntegrated = true;
  cases.push_back({"shade+clip+jitter+preint", all});
  return cases;
}

bool rendersEffects(const std::string& backend) {
  return builtinRegistries().backends.create(backend, "backend", {})->capabilities().effects;
}

// A volume with structure at several scales, its ramp and an orbit camera.
struct EffectsScene {
  Volume volume = test::deviceTestVolume({40, 36, 30});
  TransferFunction tf = test::deviceTestRamp();
  Camera camera = orbitCamera(volume.geometry(), 35.0, 25.0, 1.0, Projection::Perspective, 30.0);
};

// The float backends against the reference (its own instances would compare it with itself).
std::vector<std::string> backendsButTheReference() {
  std::vector<std::string> names;
  for (const auto& name : test::compiledBackends())
    if (name != "reference") names.push_back(name);
  return names;
}

class EffectsVersusReference : public ::testing::TestWithParam<std::string> {};

TEST_P(EffectsVersusReference, EveryEffectMatchesTheReference) {
  const std::string backend = GetParam();
  if (!test::requireBackend(backend)) GTEST_SKIP() << backend << " unavailable";
  if (!rendersEffects(backend)) GTEST_SKIP() << backend << " renders no effects (capabilities().effects is off)";
  const EffectsScene scene;
  for (const auto& [name, effects] : effectCases(scene.volume.geometry())) {
    const Image reference =
        test::renderWithEffects("reference", scene.volume, scene.camera, scene.tf, effects, 64, 64, 0.7);
    ASSERT_TRUE(test::showsSomething(reference, 300)) << name;
    const Image image = test::renderWithEffects(backend, scene.volume, scene.camera, scene.tf, effects, 64, 64, 0.7);
    EXPECT_EQ(test::budgetViolation(test::compareImages(image, reference), test::Budget{}), "")
        << backend << " " << name;
  }
}

TEST_P(EffectsVersusReference, NearestPointSamplingMatchesTheReference) {
  const std::string backend = GetParam();
  if (!test::requireBackend(backend)) GTEST_SKIP() << backend << " unavailable";
  const EffectsScene scene;
  // Each gradient rule (the reference's `auto` is central; within a voxel of the faces the
  // rules differ by where central's taps fall, so each is compared with itself).
  std::vector<Effects> cases(1);
  for (const GradientMethod method :
       {GradientMethod::Central, GradientMethod::Precomputed, GradientMethod::Trilinear}) {
    Effects shade;
    shade.shading.enabled = true;
    shade.shading.gradient = method;
    cases.push_back(shade);
  }
  for (const Effects& effects : cases) {
    StageTimer timer;
    auto render = [&](const std::string& name, Interpolation interpolation) {
      InProcessBlocks renderer(builtinRegistries(), name, scene.volume, 1, timer, {}, effects.ghostVoxels(0.7));
      RenderParams params{&scene.tf, 0.7, 0.999, 0, interpolation};
      params.effects = &effects;
      return renderer.render(scene.camera, params, 48, 48, timer);
    };
    const Image reference = render("reference", Interpolation::Nearest);
    EXPECT_GT(test::compareImages(reference, render("reference", Interpolation::Exact)).maxAbs8, 2.0)
        << "nearest differs visibly from trilinear";
    EXPECT_EQ(
        test::budgetViolation(test::compareImages(render(backend, Interpolation::Nearest), reference), test::Budget{}),
        "")
        << backend << " " << effects.variantName() << " " << gradientMethodName(effects.shading.gradient);
  }
}

// Texture-filtered sampling takes every gradient rule (the trilinear rule reads the cell's texels
// unfiltered), within the filtered budget against the reference's exact sampling.
TEST_P(EffectsVersusReference, FilteredSamplingTakesEveryGradientRule) {
  const std::string backend = GetParam();
  if (!test::requireBackend(backend)) GTEST_SKIP() << backend << " unavailable";
  if (!builtinRegistries().backends.create(backend, "backend", {})->capabilities().filteredInterpolation)
    GTEST_SKIP() << backend << " has no filtered sampling";
  const EffectsScene scene;
  for (const GradientMethod method :
       {GradientMethod::Central, GradientMethod::Precomputed, GradientMethod::Trilinear}) {
    Effects shade;
    shade.shading.enabled = true;
    shade.shading.gradient = method;
    auto render = [&](const std::string& name, Interpolation interpolation) {
      StageTimer timer;
      InProcessBlocks renderer(builtinRegistries(), name, scene.volume, 1, timer, {}, shade.ghostVoxels(0.7));
      RenderParams params{&scene.tf, 0.7, 0.999, 0, interpolation};
      params.effects = &shade;
      return renderer.render(scene.camera, params, 48, 48, timer);
    };
    EXPECT_EQ(test::budgetViolation(test::compareImages(render(backend, Interpolation::Filtered),
                                                        render("reference", Interpolation::Exact)),
                                    test::filteredBudget(backend)),
              "")
        << backend << " " << gradientMethodName(method);
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, EffectsVersusReference, ::testing::ValuesIn(backendsButTheReference()),
                         [](const auto& test) { return test.param; });

class EffectsInBlocks : public ::testing::TestWithParam<std::string> {};

TEST_P(EffectsInBlocks, BlocksBlendToTheWholeWithEffects) {
  const std::string backend = GetParam();
  if (!test::requireBackend(backend)) GTEST_SKIP() << backend << " unavailable";
  if (!rendersEffects(backend)) GTEST_SKIP() << backend << " renders no effects (capabilities().effects is off)";
  const EffectsScene scene;
  for (const auto& [name, effects] : effectCases(scene.volume.geometry())) {
    if (effects.mode == RayMode::MaximumIntensity) continue;  // one block only (its own test)
    const Image whole =
        test::renderWithEffects(backend, scene.volume, scene.camera, scene.tf, effects, 48, 48, 0.7, 1, 1.0);
    const Image split =
        test::renderWithEffects(backend, scene.volume, scene.camera, scene.tf, effects, 48, 48, 0.7, 3, 1.0);
    const test::Comparison diff = test::compareImages(split, whole);
    // The float backends step positions in float from each block's own first sample, so
    // bisected iso hits move by float rounding: 1.0e-5 at worst here, the rest 2.5e-6 or less.
    const double bound = backend == "reference" ? 1e-6 : 3e-5;
    if (effects.shading.enabled && effects.shading.gradient == GradientMethod::Trilinear && backend != "reference") {
      // The cell's derivative jumps across cell faces: a sample whose float position rounds to
      // the other side of one in a block takes the neighbour's (1 pixel of 2304 here, by 0.003).
      int apart = 0;
      for (std::size_t i = 0; i < whole.pixelCount(); ++i)
        apart += glm::any(glm::greaterThan(glm::abs(whole.pixels()[i] - split.pixels()[i]), Rgba(bound))) ? 1 : 0;
      EXPECT_LE(apart, 3) << name;
      EXPECT_LT(diff.maxAbsFloat, 0.01) << name;
      continue;
    }
    EXPECT_LT(diff.maxAbsFloat, bound) << name;
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, EffectsInBlocks, ::testing::ValuesIn(test::compiledBackends()),
                         [](const auto& test) { return test.param; });

class EffectsOnEveryBackend : public ::testing::TestWithParam<std::string> {};

TEST_P(EffectsOnEveryBackend, SparseVolumesTakeEffectsToo) {
  const std::string backend = GetParam();
  if (!test::requireBackend(backend)) GTEST_SKIP() << backend << " unavailable";
  if (!rendersEffects(backend)) GTEST_SKIP() << backend << " renders no effects (capabilities().effects is off)";
  const EffectsScene scene;
  const Volume sparse(scene.volume.geometry(),
                      std::make_shared<SparseField>(sparsify(convertVoxels(scene.volume, VoxelType::Float32))),
                      Index3(0));
  for (const auto& [name, effects] : effectCases(scene.volume.geometry())) {
    if (effects.shading.enabled && effects.shading.gradient == GradientMethod::Precomputed) {
      // Refused by name (gradients.hpp): a sparse field keeps no gradient volume.
      EXPECT_THROW(test::renderWithEffects(backend, sparse, scene.camera, scene.tf, effects, 40, 40, 0.7), Error)
          << backend;
      continue;
    }
    const Image dense = test::renderWithEffects(backend, scene.volume, scene.camera, scene.tf, effects, 40, 40, 0.7);
    const Image image = test::renderWithEffects(backend, sparse, scene.camera, scene.tf, effects, 40, 40, 0.7);
    EXPECT_LT(test::compareImages(image, dense).maxAbsFloat, 1e-4) << backend << " " << name;
  }
}

TEST(EffectsConformance, MaximumIntensityOverSeveralBlocksIsRefused) {
  const EffectsScene scene;
  Effects mip;
  mip.mode = RayMode::MaximumIntensity;
  test::expectErrorMentioning(
      [&] { test::renderWithEffects("reference", scene.volume, scene.camera, scene.tf, mip, 16, 16, 1.0, 2); },
      {"maximum-intensity", "one block"});
}

// A backend that renders no effects (as one added before it learns them would be).
class PlainOnlyRenderer final : public Renderer {
 public:
  std::string name() const override { return "plain-only"; }
  Capabilities capabilities() const override { return {}; }
  void setVolume(const Block&, StageTimer&) override {}
  void render(const Camera&, const RenderParams&, Image&, StageTimer&) override {}
};

TEST(EffectsConformance, BackendsWithoutEffectsRefuseNamingThem) {
  const TransferFunction tf = test::deviceTestRamp();
  Effects shade;
  shade.shading.enabled = true;
  shade.jitterSeed = 3;
  RenderParams params{&tf};
  params.effects = &shade;
  const PlainOnlyRenderer renderer;
  test::expectErrorMentioning([&] { requireSupported(renderer, params, false); }, {"plain-only", "shade+jitter"});
  const Effects none;
  params.effects = &none;
  requireSupported(renderer, params, false);  // no effects: nothing to refuse
  for (const std::string& backend : test::availableBackends()) EXPECT_TRUE(rendersEffects(backend)) << backend;
}

TEST_P(EffectsOnEveryBackend, AnEmptyEffectSetRendersThePlainImage) {
  // An empty effect set takes the plain kernel: bit for bit the image without effects. (That
  // the plain kernel is as fast as before effects existed is bench/effects_off.py's to show.)
  const std::string backend = GetParam();
  if (!test::requireBackend(backend)) GTEST_SKIP() << backend << " unavailable";
  const EffectsScene scene;
  const Image plain = test::renderVolume(backend, scene.volume, scene.camera, scene.tf, 40, 40, 0.7);
  const Image none = test::renderWithEffects(backend, scene.volume, scene.camera, scene.tf, Effects{}, 40, 40, 0.7);
  EXPECT_EQ(test::compareImages(plain, none).maxAbsFloat, 0.0) << backend;
}

// The precomputed gradients are built by the first frame that asks for them, kept across
// frames of any method and counted in every shaded frame's record (gradients.hpp).
TEST_P(EffectsOnEveryBackend, TheGradientVolumeIsBuiltOnceAndCounted) {
  const std::string backend = GetParam();
  if (!test::requireBackend(backend)) GTEST_SKIP() << backend << " unavailable";
  if (!rendersEffects(backend)) GTEST_SKIP() << backend << " renders no effects (capabilities().effects is off)";
  const EffectsScene scene;
  Effects effects;
  effects.shading.enabled = true;
  StageTimer setup;
  InProcessBlocks renderer(builtinRegistries(), backend, scene.volume, 1, setup, {}, effects.ghostVoxels(0.7));
  RenderParams params{&scene.tf, 0.7, 0.999, 0, Interpolation::Exact};
  params.effects = &effects;
  const std::uint64_t bytes = gradientVolumeBytes(scene.volume.dims());
  struct Frame {
    GradientMethod method;
    bool builds;
  };
  const Frame frames[] = {{GradientMethod::Precomputed, true},  {GradientMethod::Precomputed, false},
                          {GradientMethod::Trilinear, false},   {GradientMethod::Central, false},
                          {GradientMethod::Precomputed, false}, {GradientMethod::Trilinear, false}};
  Image first;
  for (std::size_t i = 0; i < std::size(frames); ++i) {
    effects.shading.gradient = frames[i].method;
    StageTimer timer;
    const Image image = renderer.render(scene.camera, params, 40, 40, timer);
    const std::string method = gradientMethodName(frames[i].method);
    EXPECT_EQ(timer.counter("gradient_" + method), 1.0) << backend << " frame " << i;
    EXPECT_EQ(timer.counter("gradient_bytes"), frames[i].method == GradientMethod::Precomputed ? bytes : 0.0)
        << backend << " frame " << i;
    EXPECT_EQ(timer.counter("gradient_build_seconds") > 0.0, frames[i].builds) << backend << " frame " << i;
    if (i == 0) first = image;
    if (i == 4) {
      EXPECT_EQ(test::compareImages(image, first).maxAbsFloat, 0.0) << backend << ": the kept volume";
    }
    if (i == 5) {
      EXPECT_GT(test::compareImages(image, first).maxAbsFloat, 0.0) << backend << ": methods differ";
    }
  }
  // auto: the reference evaluates central differences; the others precompute what fits.
  effects.shading.gradient = GradientMethod::Auto;
  StageTimer timer;
  renderer.render(scene.camera, params, 40, 40, timer);
  EXPECT_EQ(timer.counter(backend == "reference" ? "gradient_central" : "gradient_precomputed"), 1.0) << backend;
  // A maximum is never lit: shading on with MIP builds and counts no gradients.
  Effects mip = effects;
  mip.mode = RayMode::MaximumIntensity;
  mip.shading.gradient = GradientMethod::Precomputed;
  StageTimer mipSetup, mipTimer;
  InProcessBlocks fresh(builtinRegistries(), backend, scene.volume, 1, mipSetup, {}, mip.ghostVoxels(0.7));
  params.effects = &mip;
  fresh.render(scene.camera, params, 40, 40, mipTimer);
  EXPECT_EQ(mipTimer.counter("gradient_precomputed"), 0.0) << backend;
  EXPECT_EQ(mipTimer.counter("gradient_build_seconds"), 0.0) << backend;
}

INSTANTIATE_TEST_SUITE_P(AllBackends, EffectsOnEveryBackend, ::testing::ValuesIn(test::compiledBackends()),
                         [](const auto& test) { return test.param; });

}  // namespace
}  // namespace vl3
