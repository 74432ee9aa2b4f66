// Hard cases on every backend that runs here and every compositor: each asserts a value
// (a closed form, the reference backend, or a bound derived here), with a note on what a
// naive renderer gets wrong. The cases and bounds are listed in docs/stability.md.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <mutex>

#include "compositing_fixtures.hpp"
#include "test_support.hpp"
#include "vl3/comm/in_process.hpp"
#include "vl3/communicator.hpp"
#include "vl3/loaders/amr.hpp"
#include "vl3/loaders/synthetic.hpp"

namespace vl3 {
namespace {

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

// Each case below but the compositors' runs once per compiled backend: instances .../<backend>,
// labelled backend:<name>; one that cannot run here is skipped with its reason, or fails when
// VL3_REQUIRE_BACKENDS names it.
class Stability : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (!test::requireBackend(GetParam())) GTEST_SKIP() << GetParam() << " unavailable";
  }
  const std::string& backend() const { return GetParam(); }
  // This backend against the reference on one scene, within the conformance budget, finite.
  void expectLikeReference(const Volume& volume, const Camera& camera, const TransferFunction& tf,
                           const std::string& what, int blocks = 1, double step = 0.7) const;
};

// 1. Tiny steps. Naive: alpha per sample as 1 - (1 - a)^dt cancels to 0 in float when dt is
// tiny, so the slab vanishes; and 80,000 float products drift. Bound: relative error of the
// transmittance <= 1e-4 against exp(-sigma L).
TEST_P(Stability, TinyStepsConvergeToBeerLambert) {
  const double alpha0 = 0.05, sigma = -std::log1p(-alpha0);
  const TransferFunction tf({{0.0, {1.0, 0.5, 0.25}}}, {{0.0, alpha0}}, 1.0);
  const std::int64_t length = 8;
  const double transmittance = std::exp(-sigma * static_cast<double>(length));
  if (backend() == "glsl" && isLlvmpipe()) {
    // llvmpipe ends a shader after 65,535 loop iterations: 80,000 samples must be refused, not cut.
    test::expectErrorMentioning(
        [&] { test::renderVolume(backend(), constantSlab(100.0, length), slabCamera(length), tf, 1, 1, 1e-4, 1, 1.0); },
        {"65,535", "llvmpipe", "--step"});
    // At 3e-4 voxel (46,000 samples along the longest ray) it runs, and converges as the others.
    const Image image =
        test::renderVolume(backend(), constantSlab(100.0, length), slabCamera(length), tf, 1, 1, 3e-4, 1, 1.0);
    EXPECT_NEAR((1.0 - image.at(0, 0).a) / transmittance, 1.0, 1e-4) << "at 3e-4";
    return;
  }
  const Image image =
      test::renderVolume(backend(), constantSlab(100.0, length), slabCamera(length), tf, 1, 1, 1e-4, 1, 1.0);
  const Rgba p = image.at(0, 0);
  EXPECT_NEAR((1.0 - p.a) / transmittance, 1.0, 1e-4);
  EXPECT_NEAR(p.g / (0.5 * (1.0 - transmittance)), 1.0, 1e-4);
}

// 2. Huge extinction. Naive: exp(-sigma dt) underflows or sigma is inf, giving inf * 0 = NaN
// colour, or alpha stays just under 1. Values: alpha exactly 1, colour exactly the emission.
TEST_P(Stability, HugeExtinctionSaturatesExactly) {
  for (double opacity : {1.0, 1.0 - 1e-12}) {  // sigma = inf, and sigma = 27.6 per unit
    const TransferFunction tf({{0.0, {0.2, 0.4, 0.8}}}, {{0.0, opacity}}, 1e-3);  // per 1/1000 voxel: sigma >= 2.7e4
    for (double step : {1e-3, 1.0, 4.0}) {
      const Image image = test::renderVolume(backend(), constantSlab(100.0, 8), slabCamera(8), tf, 1, 1, step, 1, 1.0);
      ASSERT_TRUE(allFinite(image));
      const Rgba p = image.at(0, 0);
      EXPECT_EQ(p.a, 1.0f) << "opacity " << opacity << " step " << step;
      EXPECT_NEAR(p.b, 0.8, 1e-6);
    }
  }
}

// 3. Step and scale invariance. Naive: opacity per sample rather than per distance makes the
// image depend on the step; absolute epsilons break at spacing 1000 or 0.001.
TEST_P(Stability, SameImageAtEveryWorldScaleAndConvergingSteps) {
  Volume base = makeSyntheticVolume("marschner-lobb", {33, 33, 33}, VoxelType::Float32);
  const ValueRange range = computeRange(base);
  const TransferFunction tf = TransferFunction::ramp(range.min, range.max, 0.3);
  const Image unit =
      test::renderVolume(backend(), base, orbitCamera(base.geometry(), 30, 20, 1.0), tf, 48, 48, 0.5, 1, 1.0);
  for (double scale : {1000.0, 0.001}) {
    Volume scaled = base;
    scaled.geometry().spacing *= scale;
    scaled.geometry().origin = glm::dvec3(-7.0 * scale);
    const Image image =
        test::renderVolume(backend(), scaled, orbitCamera(scaled.geometry(), 30, 20, 1.0), tf, 48, 48, 0.5, 1, 1.0);
    EXPECT_LE(test::compareImages(unit, image).maxAbsFloat, 2e-4) << "at scale " << scale;
  }
  // Halving the step: the change shrinks with the step (first-order quadrature at least).
  std::vector<double> changes;
  Image previous =
      test::renderVolume(backend(), base, orbitCamera(base.geometry(), 30, 20, 1.0), tf, 48, 48, 2.0, 1, 1.0);
  for (double step : {1.0, 0.5, 0.25}) {
    const Image image =
        test::renderVolume(backend(), base, orbitCamera(base.geometry(), 30, 20, 1.0), tf, 48, 48, step, 1, 1.0);
    changes.push_back(test::compareImages(previous, image).maxAbsFloat);
    previous = image;
  }
  EXPECT_LT(changes[1], 0.75 * changes[0]);
  EXPECT_LT(changes[2], 0.75 * changes[1]);
}

// 4. Deep compositing: 256 layers of alpha 1e-3. Naive: blending in arbitrary order, or
// un-premultiplied float accumulation, drifts. Bound 1e-5 against a double composite; the
// first and last layers swapped must be detected (difference ~2e-4).
TEST(StabilityCompositing, DeepCompositingOf256LowAlphaLayers) {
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
  for (const auto& name : test::compiledCompositors()) {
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

void Stability::expectLikeReference(const Volume& volume, const Camera& camera, const TransferFunction& tf,
                                    const std::string& what, int blocks, double step) const {
  const Image reference = test::renderVolume("reference", volume, camera, tf, 40, 36, step, 1, 1.0);
  ASSERT_TRUE(allFinite(reference)) << what;
  const Image image = test::renderVolume(backend(), volume, camera, tf, 40, 36, step, blocks, 1.0);
  EXPECT_TRUE(allFinite(image)) << what;
  const std::string violation = test::budgetViolation(test::compareImages(reference, image), test::Budget{});
  EXPECT_EQ(violation, "") << what << ", " << blocks << " block(s)";
}

Volume unitField(VoxelType type = VoxelType::Float32) {
  return makeSyntheticVolume("marschner-lobb", {25, 23, 21}, type);
}

// 5. Bad voxel values: denormals and the extremes of the type, among NaN and +-Inf. Naive: a
// lerp written a + f (b - a) overflows between the largest finite values of opposite sign;
// denormals flushed to zero on one backend and not another. Policy: they are finite data,
// classified by the transfer function (clamped to its domain) like any other value.
TEST_P(Stability, DenormalsAndTypeExtremesAreOrdinaryData) {
  Volume field = unitField();
  for (std::int64_t x = 3; x < 22; x += 6)
    for (std::int64_t y = 4; y < 20; y += 5) {
      field.setValue(x, y, 10, FLT_MAX);
      field.setValue(x, y + 1, 11, 1e-40);  // a float32 denormal
      field.setValue(x + 1, y, 9, -FLT_MAX);
      // And the non-finite values, whose documented policy (transparent samples) must hold
      // here too without disturbing the extremes next to them.
      field.setValue(x, y + 2, 13, std::nanf(""));
      field.setValue(x + 2, y, 7, INFINITY);
      field.setValue(x + 2, y + 1, 7, -INFINITY);
    }
  const TransferFunction tf({{0.0, {0.1, 0.3, 0.9}}, {1.0, {0.9, 0.4, 0.1}}}, {{0.0, 0.0}, {1.0, 0.5}}, std::nullopt);
  expectLikeReference(field, orbitCamera(field.geometry(), 25, 15, 1.0), tf, "float extremes");
  for (VoxelType type : {VoxelType::Int32, VoxelType::UInt16, VoxelType::Int8}) {
    Volume ints(Geometry{{17, 15, 13}, {1, 1, 1}, {0, 0, 0}}, type);
    const double lo = type == VoxelType::Int32 ? -2147483648.0 : (type == VoxelType::Int8 ? -128.0 : 0.0);
    const double hi = type == VoxelType::Int32 ? 2147483647.0 : (type == VoxelType::Int8 ? 127.0 : 65535.0);
    for (std::int64_t z = 0; z < 13; ++z)
      for (std::int64_t y = 0; y < 15; ++y)
        for (std::int64_t x = 0; x < 17; ++x)
          ints.setValue(x, y, z, (x + y + z) % 3 == 0 ? hi : ((x * y) % 5 == 0 ? lo : 0.0));
    const TransferFunction range({{lo, {0, 0, 1}}, {hi, {1, 0, 0}}}, {{lo, 0.0}, {hi, 0.4}}, std::nullopt);
    expectLikeReference(ints, orbitCamera(ints.geometry(), 40, 25, 1.0), range,
                        std::string(voxelTypeName(type)) + " extremes");
  }
}

// 6. Degenerate transfer functions. Naive: division by a zero-width segment, NaN from a
// zero data range, alpha 1 turned into an infinite extinction times a zero distance.
TEST_P(Stability, DegenerateTransferFunctions) {
  const Volume field = unitField();
  const Camera camera = orbitCamera(field.geometry(), 20, 30, 1.0);
  const glm::dvec3 white(1.0);
  // A zero-width step at 0.5. The float backends classify through core's 4096-entry table
  // over the domain [0, 1], where the jump becomes a ramp between the two entries around
  // 0.5 (2047/4095 and 2048/4095): they are held to the budget against the reference on
  // that ramp, and so is the reference's own exact jump (finite, and within the budget
  // of the one-entry ramp: they differ only for samples between the two entries).
  const TransferFunction jump({{0.0, white}, {1.0, white}}, {{0.0, 0.0}, {0.5, 0.0}, {0.5, 0.8}, {1.0, 0.8}},
                              std::nullopt);
  const TransferFunction tabulated({{0.0, white}, {1.0, white}},
                                   {{0.0, 0.0}, {2047.0 / 4095.0, 0.0}, {2048.0 / 4095.0, 0.8}, {1.0, 0.8}},
                                   std::nullopt);
  const Image reference = test::renderVolume("reference", field, camera, tabulated, 40, 36, 0.7, 1, 1.0);
  const Image exactJump = test::renderVolume("reference", field, camera, jump, 40, 36, 0.7, 1, 1.0);
  EXPECT_TRUE(allFinite(exactJump));
  EXPECT_EQ(test::budgetViolation(test::compareImages(reference, exactJump), test::Budget{}), "")
      << "reference, exact zero-width step against its one-entry ramp";
  const Image image = test::renderVolume(backend(), field, camera, jump, 40, 36, 0.7, 1, 1.0);
  EXPECT_EQ(test::budgetViolation(test::compareImages(reference, image), test::Budget{}), "") << "zero-width step";
  expectLikeReference(field, camera, TransferFunction({{0.3, {0.2, 0.5, 0.7}}}, {{0.3, 0.02}}, std::nullopt),
                      "single control point");
  expectLikeReference(field, camera, TransferFunction({{0.0, white}}, {{0.0, 1.0}}, std::nullopt), "all opaque");
  const TransferFunction transparent({{0.0, white}}, {{0.0, 0.0}, {1.0, 0.0}}, std::nullopt);
  const Image empty = test::renderVolume(backend(), field, camera, transparent, 40, 36, 0.7, 1, 1.0);
  for (const auto& p : empty.pixels()) ASSERT_EQ(p, Rgba(0.0f)) << "all-transparent must be empty";
  // A constant volume: the data range has zero width; the default ramp must still be defined.
  Volume constant(Geometry{{12, 12, 12}, {1, 1, 1}, {0, 0, 0}}, VoxelType::Float32);
  for (std::int64_t z = 0; z < 12; ++z)
    for (std::int64_t y = 0; y < 12; ++y)
      for (std::int64_t x = 0; x < 12; ++x) constant.setValue(x, y, z, 42.0);
  const ValueRange range = computeRange(constant);
  expectLikeReference(constant, orbitCamera(constant.geometry(), 10, 10, 1.0),
                      TransferFunction::ramp(range.min, range.max, 0.3), "constant volume, default ramp");
}

// 7. Geometry. Naive: a camera exactly on a face or a block plane double-counts or drops the
// samples on it; a near plane inside the volume starts rays at the wrong sample; extreme
// fields of view overflow the ray basis. Each scene: backends against the reference, and
// 1 against 8 blocks for the same backend within 1e-5.
TEST_P(Stability, CamerasOnFacesCornersAndBlockPlanes) {
  const Volume field = unitField();
  const Geometry& g = field.geometry();
  const glm::dvec3 centre = 0.5 * (g.worldMin() + g.worldMax());
  const TransferFunction tf({{0.0, {0.1, 0.3, 0.9}}, {1.0, {0.9, 0.4, 0.1}}}, {{0.0, 0.0}, {1.0, 0.4}}, std::nullopt);
  const Decomposition two(field.dims(), 2);
  const double plane = g.origin.x + static_cast<double>(two.blocks()[0].ownedHi.x) * g.spacing.x;
  std::vector<std::pair<std::string, Camera>> cameras;
  Camera onFace = orbitCamera(g, 0, 0, 1.0);
  onFace.eye = {g.worldMin().x, centre.y + 0.3, centre.z - 0.2};
  onFace.target = onFace.eye + glm::dvec3(1, 0.05, 0.02);
  onFace.fovYDegrees = 80;
  cameras.emplace_back("eye on the x face", onFace);
  Camera corner = onFace;
  corner.eye = g.worldMin();
  corner.target = centre;
  cameras.emplace_back("eye on a corner", corner);
  Camera onPlane = onFace;
  onPlane.eye = {plane, centre.y, centre.z};
  onPlane.target = {plane, g.worldMax().y, centre.z + 0.5};
  cameras.emplace_back("eye on a block plane", onPlane);
  Camera alongPlane;  // rays parallel to z, the middle column exactly on the block plane
  alongPlane.projection = Projection::Orthographic;
  alongPlane.eye = {plane, centre.y, g.worldMax().z + 30.0};
  alongPlane.target = {plane, centre.y, centre.z};
  alongPlane.up = {0, 1, 0};
  alongPlane.orthoHeight = 1.2 * (g.worldMax().y - g.worldMin().y);
  cameras.emplace_back("rays along a block face", alongPlane);
  Camera nearInside = orbitCamera(g, 35, 20, 1.0);
  nearInside.nearDistance = glm::length(nearInside.eye - centre);
  cameras.emplace_back("perspective, near plane through the centre", nearInside);
  Camera orthoNear = alongPlane;
  orthoNear.eye.x = centre.x + 0.37;
  orthoNear.target.x = orthoNear.eye.x;
  orthoNear.nearDistance = 30.0 + 0.5 * (g.worldMax().z - g.worldMin().z);
  cameras.emplace_back("orthographic, near plane inside", orthoNear);
  Camera narrow = orbitCamera(g, 30, 10, 1.0);
  narrow.fovYDegrees = 0.01;
  cameras.emplace_back("field of view 0.01 degree", narrow);
  Camera wide = orbitCamera(g, 30, 10, 1.0);
  wide.eye = centre + glm::dvec3(0.5, -0.7, 0.3);
  wide.fovYDegrees = 179.0;
  cameras.emplace_back("field of view 179 degrees", wide);
  for (const auto& [what, camera] : cameras) {
    expectLikeReference(field, camera, tf, what);
    const Image one = test::renderVolume(backend(), field, camera, tf, 41, 35, 0.7, 1, 1.0);
    const Image eight = test::renderVolume(backend(), field, camera, tf, 41, 35, 0.7, 8, 1.0);
    EXPECT_LE(test::compareImages(one, eight).maxAbsFloat, 1e-5) << what << ": 1 vs 8 blocks";
  }
}

// 8 (part). Spacing ratios of 1000:1. Naive: a step in voxels of one axis becomes a
// thousand voxels on another; epsilons relative to one axis miss the others.
TEST_P(Stability, SpacingRatioOfAThousand) {
  Volume field = unitField();
  field.geometry().spacing = {1.0, 1.0, 1000.0};
  const TransferFunction tf({{0.0, {0.1, 0.3, 0.9}}, {1.0, {0.9, 0.4, 0.1}}}, {{0.0, 0.0}, {1.0, 0.4}}, 1.0);
  for (double azimuth : {0.0, 33.0, 90.0})
    expectLikeReference(field, orbitCamera(field.geometry(), azimuth, 5, 1.0), tf,
                        "spacing 1:1:1000, azimuth " + std::to_string(azimuth), 1, 0.9);
}

// 9. Sparse and AMR seams. Naive: a sample on a page face reads the wrong brick, a fine box's
// face is counted by both levels (double opacity) or by neither (a crack), a level placed by
// cell corners instead of centres shifts by half a cell. A field of one value stored as
// checkerboard bricks and tiles, and as three AMR levels with ratios 4x2x2 and 2 whose box
// faces lie on the rays, must render as the dense volume of that value (1e-5), and 1 block
// as 4 blocks, with orthographic rays on the page, box and block planes.
Volume seamAmr(float value) {
  AmrHierarchy h;
  h.coarseCells = {6, 4, 4};
  h.where = "seam hierarchy";
  h.levels.resize(3);
  h.levels[0].boxes = {{{0, 0, 0}, {5, 3, 3}, {}}};
  h.levels[1].ratio = {4, 2, 2};
  h.levels[1].boxes = {{{4, 2, 0}, {15, 5, 7}, {}}};
  h.levels[2].ratio = {2, 2, 2};
  h.levels[2].boxes = {{{10, 6, 4}, {25, 9, 11}, {}}, {{26, 6, 4}, {33, 9, 11}, {}}};
  for (auto& level : h.levels)
    for (auto& box : level.boxes)
      box.values.assign(static_cast<std::size_t>(box.cells().x * box.cells().y * box.cells().z), value);
  auto field = std::make_shared<SparseField>(amrField(h));
  return Volume(field->geometry(), field, Index3(0));
}

Volume seamPages(const Geometry& geometry, float value) {
  auto field = std::make_shared<SparseField>(geometry);
  LevelSource source;
  source.dims = geometry.dims;
  source.explicitPage = [](const Index3& page) { return (page.x + page.y + page.z) % 2 == 0; };
  source.constant = [value](const Index3&) { return value; };
  source.value = [value](const Index3&) { return value; };
  field->addLevel(source);
  return Volume(geometry, field, Index3(0));
}

// Orthographic along `axis` with pixel centres on lattice points, so rows lie on page, box
// and block planes.
Camera latticeCamera(const Geometry& g, int axis, int pixels) {
  const int up = axis == 2 ? 1 : 2;
  const glm::dvec3 centre = 0.5 * (g.worldMin() + g.worldMax());
  Camera camera;
  camera.projection = Projection::Orthographic;
  camera.target = centre;
  camera.target[up] = g.origin[up] + g.spacing[up] * (0.5 * pixels - 0.5);  // pixel row j on point j
  camera.eye = camera.target;
  camera.eye[axis] -= 40.0;
  camera.up = glm::dvec3(0.0);
  camera.up[up] = 1.0;
  camera.orthoHeight = g.spacing[up] * static_cast<double>(pixels);
  return camera;
}

TEST_P(Stability, SparseAndAmrSeamsAreInvisible) {
  const float value = 0.6f;
  const TransferFunction tf({{0.0, {0.9, 0.5, 0.2}}}, {{0.0, 0.08}}, 1.0);
  const Volume amr = seamAmr(value);
  const Geometry g = amr.geometry();
  ASSERT_EQ(g.dims, Index3(48, 16, 16));
  Volume dense(g, VoxelType::Float32);
  for (std::int64_t i = 0; i < dense.voxelCount(); ++i) dense.mutableVoxels<float>()[i] = value;
  const Volume pages = seamPages(g, value);
  for (const auto& [what, camera] : {std::pair{std::string("along x"), latticeCamera(g, 0, 16)},
                                     std::pair{std::string("along z"), latticeCamera(g, 2, 16)},
                                     std::pair{std::string("orbit"), orbitCamera(g, 30, 20, 1.0)}}) {
    const Image expected = test::renderVolume(backend(), dense, camera, tf, 24, 16, 0.5, 1, 1.0);
    ASSERT_GT(expected.at(12, 8).a, 0.1f) << what;
    for (const auto& [kind, volume] : {std::pair{"AMR", &amr}, std::pair{"pages", &pages}}) {
      const Image one = test::renderVolume(backend(), *volume, camera, tf, 24, 16, 0.5, 1, 1.0);
      EXPECT_LE(test::compareImages(expected, one).maxAbsFloat, 1e-5) << kind << ", " << what;
      const Image four = test::renderVolume(backend(), *volume, camera, tf, 24, 16, 0.5, 4, 1.0);
      EXPECT_LE(test::compareImages(one, four).maxAbsFloat, 1e-5) << kind << ", " << what << ", 4 blocks";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, Stability, ::testing::ValuesIn(test::compiledBackends()),
                         [](const auto& test) { return test.param; });

}  // namespace
}  // namespace vl3
