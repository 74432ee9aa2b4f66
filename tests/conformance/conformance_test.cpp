// Conformance: every registered backend against the reference on real and built-in
// volumes, six cameras, three transfer functions and three step sizes, within budgets.
#include <gtest/gtest.h>

#include "declared_budgets.hpp"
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

// The budgets each backend's README states (exact interpolation, and filtered where offered).
test::Budget exactBudget() { return {2.0, 0.999, 50.0}; }
// Filtered sampling's budget is the device's: texture units (and llvmpipe, for 8-bit
// textures) interpolate in 8-bit fixed point. A backend whose README states a wider one
// declares it from its folder (vl3_conformance_budget), with the reason there.
test::Budget filteredBudget(const std::string& backend) {
  for (const auto& declared : test::kDeclaredBudgets)
    if (declared.backend == backend && declared.interpolation == "filtered") return declared.budget;
  return {6.0, 0.99, 40.0};
}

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

}  // namespace
}  // namespace vl3
