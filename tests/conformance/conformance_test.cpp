// Conformance: every available backend against the reference on real and built-in
// volumes, from every standard camera and transfer function: max 2/255, PSNR >= 50 dB.
#include <gtest/gtest.h>

#include "test_support.hpp"
#include "vl3/synthetic.hpp"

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

std::vector<std::string> backendsUnderTest() {
  std::vector<std::string> names;
  for (const auto* entry : builtinRegistries().backends.entries()) {
    std::string whyNot;
    if (entry->name != "reference" && entry->available(whyNot)) names.push_back(entry->name);
  }
  return names;
}

class Conformance : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(Conformance, MatchesReference) {
  const auto& [backend, datasetName] = GetParam();
  for (const auto& dataset : datasets()) {
    if (dataset.name != datasetName) continue;
    const Volume volume = dataset.load();
    const ValueRange range = computeRange(volume);
    for (const auto& [tfName, tf] : test::standardTransferFunctions(range))
      for (const auto& [cameraName, camera] : test::standardCameras(volume.geometry())) {
        const Image expected = test::renderVolume("reference", volume, camera, tf, 96, 96);
        const Image actual = test::renderVolume(backend, volume, camera, tf, 96, 96);
        const auto diff = test::compareImages(expected, actual);
        EXPECT_LE(diff.maxAbs8, 2.0) << tfName << " / " << cameraName;
        EXPECT_GE(diff.psnr, 50.0) << tfName << " / " << cameraName;
        // The scene must show something, or the comparison proves nothing.
        double coverage = 0;
        for (const auto& p : expected.pixels()) coverage += p.a > 0.01f;
        EXPECT_GT(coverage, 50) << tfName << " / " << cameraName << ": almost nothing visible";
      }
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, Conformance,
                         ::testing::Combine(::testing::ValuesIn(backendsUnderTest()),
                                            ::testing::Values("marschner_lobb", "nucleon", "HeadMRVolume", "headsq")),
                         [](const auto& test) { return std::get<0>(test.param) + "_" + std::get<1>(test.param); });

TEST(Conformance, RepeatedRendersAreBitIdentical) {
  const Volume volume = makeSyntheticVolume("marschner-lobb", {33, 33, 33}, VoxelType::UInt8);
  const TransferFunction tf = TransferFunction::ramp(0, 255);
  const Camera camera = orbitCamera(volume.geometry(), 40, 25, 1.0);
  for (const auto& backend : backendsUnderTest()) {
    const Image a = test::renderVolume(backend, volume, camera, tf, 64, 64);
    const Image b = test::renderVolume(backend, volume, camera, tf, 64, 64);
    EXPECT_EQ(test::compareImages(a, b).maxAbsFloat, 0.0) << backend;
  }
}

}  // namespace
}  // namespace vl3
