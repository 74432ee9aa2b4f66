// Every compositor x 1..8 ranks (in-process threads) x several cameras equals the
// single-rank render; wrong orders are caught; compression changes bytes, not pixels.
#include <gtest/gtest.h>

#include <algorithm>
#include <mutex>

#include "test_support.hpp"
#include "vl3/comm/in_process.hpp"
#include "vl3/communicator.hpp"
#include "vl3/loaders/synthetic.hpp"

namespace vl3 {
namespace {

const Volume& sceneVolume() {
  static const Volume volume = [] {
    Volume v = makeSyntheticVolume("marschner-lobb", {37, 31, 29}, VoxelType::Float32);
    v.geometry().spacing = {1.0, 1.1, 0.9};
    return v;
  }();
  return volume;
}

const TransferFunction& sceneTf() {
  static const TransferFunction tf({{0.0, {0.1, 0.2, 0.9}}, {1.0, {0.9, 0.3, 0.1}}}, {{0.0, 0.0}, {1.0, 0.6}},
                                   std::nullopt);
  return tf;
}

std::vector<test::NamedCamera> cameras() {
  auto all = test::standardCameras(sceneVolume().geometry());
  std::vector<test::NamedCamera> chosen;
  for (const auto& c : all)
    if (c.name != "grazing_top_face") chosen.push_back(c);  // orbit, orbit_back, along x, along -z, inside
  return chosen;
}

constexpr int kSide = 48;

// Each block's partial image, rendered on its own, and the visibility order.
struct Partials {
  std::vector<Image> images;
  std::vector<int> order;
};

Partials renderPartials(int ranks, const Camera& camera) {
  const Decomposition decomposition(sceneVolume().dims(), ranks);
  Partials partials;
  partials.order = decomposition.visibilityOrder(camera, sceneVolume().geometry());
  for (int id = 0; id < ranks; ++id) {
    StageTimer timer;
    auto renderer = builtinRegistries().backends.create("tbb", "backend");
    renderer->setVolume(extractBlock(sceneVolume(), decomposition, id), timer);
    Image image(kSide, kSide);
    renderer->render(camera, RenderParams{&sceneTf(), 0.7, 1.0}, image, timer);
    partials.images.push_back(std::move(image));
  }
  return partials;
}

struct Outcome {
  Image image;
  double bytesSent = 0;
};

Outcome compositeInProcess(const std::string& name, const Partials& partials, const CompositeOptions& options = {}) {
  Outcome outcome{Image(kSide, kSide)};
  std::mutex mutex;
  runInProcess(static_cast<int>(partials.images.size()), [&](Communicator& comm) {
    auto compositor = builtinRegistries().compositors.create(name, "compositor");
    StageTimer timer;
    Image result(kSide, kSide);
    compositor->composite(comm, partials.images[static_cast<std::size_t>(comm.rank())], partials.order, options, result,
                          timer);
    std::lock_guard lock(mutex);
    outcome.bytesSent += comm.bytesSent();
    if (comm.rank() == 0) outcome.image = std::move(result);
  });
  return outcome;
}

std::vector<std::string> compositorNames() {
  std::vector<std::string> names;
  for (const auto* entry : builtinRegistries().compositors.entries()) names.push_back(entry->name);
  return names;
}

class EveryCompositor : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryCompositor, EqualsTheSingleRankRender) {
  for (const auto& [cameraName, camera] : cameras()) {
    const Image whole = test::renderVolume("tbb", sceneVolume(), camera, sceneTf(), kSide, kSide, 0.7, 1, 1.0);
    for (int ranks = 1; ranks <= 8; ++ranks) {
      const Partials partials = renderPartials(ranks, camera);
      const Outcome outcome = compositeInProcess(GetParam(), partials);
      EXPECT_LE(test::compareImages(whole, outcome.image).maxAbsFloat, 1e-5) << cameraName << ", " << ranks << " ranks";
    }
  }
}

TEST_P(EveryCompositor, AWrongOrderIsCaught) {
  const Camera camera = orbitCamera(sceneVolume().geometry(), 30, 20, 1.0);
  const Image whole = test::renderVolume("tbb", sceneVolume(), camera, sceneTf(), kSide, kSide, 0.7, 1, 1.0);
  Partials partials = renderPartials(4, camera);
  std::swap(partials.order[0], partials.order[1]);
  EXPECT_GT(test::compareImages(whole, compositeInProcess(GetParam(), partials).image).maxAbsFloat, 1e-3);
}

TEST_P(EveryCompositor, CompressionKeepsPixelsAndSendsFewerBytes) {
  // A sparse scene: a far camera leaves most of the image empty.
  Camera camera = orbitCamera(sceneVolume().geometry(), 50, 30, 1.0);
  camera.fovYDegrees = 90.0;
  const Partials partials = renderPartials(6, camera);
  const Outcome plain = compositeInProcess(GetParam(), partials);
  CompositeOptions compressed;
  compressed.compress = true;
  const Outcome packed = compositeInProcess(GetParam(), partials, compressed);
  EXPECT_EQ(test::compareImages(plain.image, packed.image).maxAbsFloat, 0.0);
  EXPECT_LT(packed.bytesSent, 0.6 * plain.bytesSent) << plain.bytesSent << " vs " << packed.bytesSent;
}

INSTANTIATE_TEST_SUITE_P(Compositors, EveryCompositor, ::testing::ValuesIn(compositorNames()), [](const auto& test) {
  std::string name = test.param;
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
});

TEST(RadixK, ExplicitFactorsAndTheirErrors) {
  const Camera camera = orbitCamera(sceneVolume().geometry(), 120, -25, 1.0);
  const Image whole = test::renderVolume("tbb", sceneVolume(), camera, sceneTf(), kSide, kSide, 0.7, 1, 1.0);
  const Partials partials = renderPartials(8, camera);
  for (const std::vector<int>& factors : {std::vector<int>{4, 2}, {2, 4}, {2, 2, 2}, {8}}) {
    CompositeOptions options;
    options.radixK = factors;
    EXPECT_LE(test::compareImages(whole, compositeInProcess("radix-k", partials, options).image).maxAbsFloat, 1e-5);
  }
  CompositeOptions wrong;
  wrong.radixK = {3, 2};
  EXPECT_THROW(compositeInProcess("radix-k", partials, wrong), Error);
}

}  // namespace
}  // namespace vl3
