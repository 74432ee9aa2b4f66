// Conformance: every registered backend against the reference on real and built-in
// volumes, six cameras, three transfer functions and three step sizes, within budgets.
#include <gtest/gtest.h>

#include <algorithm>
#include <optional>
#include <vector>

#include "budgets.hpp"
#include "test_support.hpp"
#include "vl3/loaders/synthetic.hpp"

namespace vl3 {
namespace {

struct Dataset {
  std::string name;
  std::function<Volume()> load;
};

std::vector<Dataset> datasets() {
  auto file = [](const std::string& relative) {
    return [relative] { return loadVolume(builtinRegistries(), test::sharedData(relative), {}); };
  };
  return {{"marschner_lobb",
           [] {
             return makeSyntheticVolume("marschner-lobb", {41, 41, 41}, VoxelType::UInt8);
           }},
          {"nucleon", file("raw/nucleon/nucleon.nrrd")},
          {"HeadMRVolume", file("raw/HeadMRVolume/HeadMRVolume.mhd")},
          {"headsq", file("raw/headsq/quarter.nhdr")}};
}

// Every compiled backend but the oracle: one that cannot run here is
// skipped with its reason, or fails when VL3_REQUIRE_BACKENDS names it.
std::vector<std::string> backendsUnderTest() {
  std::vector<std::string> names;
  for (const auto* entry : builtinRegistries().backends.entries())
    if (entry->compiled && entry->name != "reference") names.push_back(entry->name);
  return names;
}

// The backends that offer filtered interpolation here (known only once they run).
std::vector<std::string> filteredBackends() {
  std::vector<std::string> names;
  for (const auto& name : test::availableBackends())
    if (builtinRegistries().backends.create(name, "backend")->capabilities().filteredInterpolation)
      names.push_back(name);
  return names;
}

using test::exactBudget;
using test::filteredBudget;

void compareWithReference(const std::string& backend, const std::string& datasetName, Interpolation interpolation,
                          const test::Budget& budget) {
  for (const auto& dataset : datasets()) {
    if (dataset.name != datasetName) continue;
    const Volume volume = dataset.load();
    const ValueRange range = computeRange(volume);
    for (const double step : {1.0, 0.5, 2.0})
      for (const auto& [tfName, tf] : test::standardTransferFunctions(range))
        for (const auto& [cameraName, camera] : test::standardCameras(volume.geometry())) {
          const std::string what = tfName + " / " + cameraName + " / step " + std::to_string(step);
          const Image expected = test::renderVolume("reference", volume, camera, tf, 96, 96, step);
          const Image actual = test::renderVolume(backend, volume, camera, tf, 96, 96, step, 1, 0.999, interpolation);
          const std::string broken = test::budgetViolation(test::compareImages(expected, actual), budget);
          EXPECT_TRUE(broken.empty()) << what << ":" << broken;
          EXPECT_TRUE(test::showsSomething(expected, 50)) << what;
        }
  }
}

class Conformance : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(Conformance, MatchesReference) {
  const auto& [backend, dataset] = GetParam();
  if (!test::requireBackend(backend)) GTEST_SKIP() << backend << " unavailable";
  compareWithReference(backend, dataset, Interpolation::Exact, exactBudget());
}

INSTANTIATE_TEST_SUITE_P(AllBackends, Conformance,
                         ::testing::Combine(::testing::ValuesIn(backendsUnderTest()),
                                            ::testing::Values("marschner_lobb", "nucleon", "HeadMRVolume", "headsq")),
                         [](const auto& test) { return std::get<0>(test.param) + "_" + std::get<1>(test.param); });

// Filtered (texture) sampling, on the backends that offer it, within its own budget.
class FilteredConformance : public Conformance {};

TEST_P(FilteredConformance, MatchesReferenceWithinItsBudget) {
  const auto& [backend, dataset] = GetParam();
  compareWithReference(backend, dataset, Interpolation::Filtered, filteredBudget(backend));
}

INSTANTIATE_TEST_SUITE_P(FilteringBackends, FilteredConformance,
                         ::testing::Combine(::testing::ValuesIn(filteredBackends()),
                                            ::testing::Values("marschner_lobb", "nucleon", "HeadMRVolume", "headsq")),
                         [](const auto& test) { return std::get<0>(test.param) + "_" + std::get<1>(test.param); });
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(FilteredConformance);

class Repeatability : public ::testing::TestWithParam<std::string> {};

TEST_P(Repeatability, RepeatedRendersAreBitIdentical) {
  const std::string backend = GetParam();
  if (!test::requireBackend(backend)) GTEST_SKIP() << backend << " unavailable";
  const Volume volume = makeSyntheticVolume("marschner-lobb", {33, 33, 33}, VoxelType::UInt8);
  const TransferFunction tf = TransferFunction::ramp(0, 255);
  const Camera camera = orbitCamera(volume.geometry(), 40, 25, 1.0);
  const Image a = test::renderVolume(backend, volume, camera, tf, 64, 64);
  const Image b = test::renderVolume(backend, volume, camera, tf, 64, 64);
  EXPECT_EQ(test::compareImages(a, b).maxAbsFloat, 0.0);
}

INSTANTIATE_TEST_SUITE_P(AllBackends, Repeatability, ::testing::ValuesIn(backendsUnderTest()),
                         [](const auto& test) { return test.param; });

// Frames of one setting reuse the sample table and the cells' classification (and a device
// keeps its copies); a new transfer function, step or ray mode builds them again, and every
// frame is the image a fresh renderer gives.
class FrameTablesReuse : public ::testing::TestWithParam<std::string> {};

TEST_P(FrameTablesReuse, TablesAreBuiltOnlyWhenWhatTheyDependOnChanges) {
  const std::string backend = GetParam();
  if (!test::requireBackend(backend)) GTEST_SKIP() << backend << " unavailable";
  if (backend == "reference") GTEST_SKIP() << "the reference evaluates the transfer function exactly: no table";
  const Volume volume = makeSyntheticVolume("marschner-lobb", {40, 40, 40}, VoxelType::UInt8);
  const Camera camera = orbitCamera(volume.geometry(), 40, 25, 1.0);
  const TransferFunction first = TransferFunction::ramp(0, 255, 0.3);
  const TransferFunction second({{0, {1, 0, 0}}, {255, {1, 1, 0}}}, {{0, 0.0}, {120, 0.0}, {121, 0.5}, {255, 0.5}},
                                std::nullopt);
  Effects mip, preIntegrated;
  mip.mode = RayMode::MaximumIntensity;
  preIntegrated.preIntegrated = true;  // its own table, which a device keeps while it holds
  struct Step {
    const char* what;
    RenderParams params;
    std::optional<bool> builds;  // unset: either, as the backend keeps its cells
  };
  std::vector<Step> steps{
      {"the first frame", {&first, 1.0}, true},
      {"the same setting", {&first, 1.0}, false},
      {"a new transfer function", {&second, 1.0}, true},
      {"the same again", {&second, 1.0}, false},
      {"a new step", {&second, 0.5}, true},
      {"MIP", {&second, 0.5, 0.999, 0, Interpolation::Exact, &mip}, true},
      {"MIP again", {&second, 0.5, 0.999, 0, Interpolation::Exact, &mip}, false},
      {"back to the first", {&first, 1.0}, true},
      // Either: a backend that classifies its cells by the pre-integrated
      // table (tbb) derives them again, the others keep theirs.
      {"pre-integrated", {&first, 1.0, 0.999, 0, Interpolation::Exact, &preIntegrated}, std::nullopt},
      {"pre-integrated again", {&first, 1.0, 0.999, 0, Interpolation::Exact, &preIntegrated}, false},
      {"pre-integrated, a new transfer function",
       {&second, 1.0, 0.999, 0, Interpolation::Exact, &preIntegrated},
       true}};
  const auto filtering = filteredBackends();
  if (std::find(filtering.begin(), filtering.end(), backend) != filtering.end()) {
    // Filtered sampling may upload the bricks again (opencl): new cells, classified anew under
    // the same transfer function as the frame before (one that hides cells).
    const auto at = steps.begin() + 4;  // after "the same again"
    steps.insert(at, {{"filtered", {&second, 1.0, 0.999, 0, Interpolation::Filtered}, std::nullopt},
                      {"filtered again", {&second, 1.0, 0.999, 0, Interpolation::Filtered}, false}});
  }
  StageTimer setup;
  InProcessBlocks reused(builtinRegistries(), backend, volume, 1, setup);
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const Step& step = steps[i];
    StageTimer timer;
    const Image image = reused.render(camera, step.params, 48, 48, timer);
    const bool built = timer.counter("tables_built") == 1.0;
    if (step.builds) {
      EXPECT_EQ(built, *step.builds) << step.what;
    }
    const auto& counters = timer.counters();
    EXPECT_EQ(counters.count("table_first_seconds"), i == 0 ? 1u : 0u) << step.what;
    EXPECT_EQ(counters.count("table_change_seconds"), built && i > 0 ? 1u : 0u) << step.what;
    StageTimer freshTimer;
    InProcessBlocks fresh(builtinRegistries(), backend, volume, 1, freshTimer);
    EXPECT_EQ(test::compareImages(image, fresh.render(camera, step.params, 48, 48, freshTimer)).maxAbsFloat, 0.0)
        << step.what;
    // Skipping never changes the image: the kept classification must skip what a fresh one does.
    for (const char* counter : {"macrocells_empty", "macrocells_skipped"})
      EXPECT_EQ(timer.counter(counter), freshTimer.counter(counter)) << step.what << ": " << counter;
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, FrameTablesReuse, ::testing::ValuesIn(backendsUnderTest()),
                         [](const auto& test) { return test.param; });

}  // namespace
}  // namespace vl3
