// The relay example's own surface: bands of any height give the single-rank image, its setting
// is a flag and a scene key, the model leaves it out, and a bad value names the flag.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "compositing_fixtures.hpp"
#include "vl3/model/model.hpp"
#include "vl3/pipeline/scene.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

ComponentSettings rows(const std::string& value) {
  ComponentSettings settings;
  settings.set("relay_rows", value);
  return settings;
}

TEST(Relay, BandsOfAnyHeightGiveTheSingleRankImage) {
  const Camera camera = orbitCamera(test::compositingVolume().geometry(), 200, 35, 1.0);
  const Image whole = test::singleRankRender(camera);
  const test::Partials partials = test::renderPartials(5, camera);
  for (const auto& [value, bands] : std::vector<std::pair<std::string, int>>{
           {"0", 1}, {"1", test::kCompositingSide}, {"7", 7}, {"48", 1}, {"1000", 1}}) {
    const test::Outcome outcome = test::compositeInProcess("relay", partials, {}, rows(value));
    EXPECT_LE(test::compareImages(whole, outcome.image).maxAbsFloat, 1e-5) << "--relay-rows " << value;
    EXPECT_EQ(outcome.rootCounters.at("relay_bands"), bands) << "--relay-rows " << value;
  }
}

TEST(Relay, ItsSettingIsAFlagAndASceneKey) {
  const auto& settings = builtinRegistries().settings;
  const auto declared =
      std::find_if(settings.begin(), settings.end(), [](const auto& s) { return s.key == "relay_rows"; });
  ASSERT_NE(declared, settings.end());
  EXPECT_EQ(declared->flag, "--relay-rows");
  EXPECT_EQ(declared->owner, "relay");
  const Scene scene = sceneFromJson(nlohmann::json::parse(R"({"compositor": "relay", "relay_rows": "16"})"),
                                    "scene.json", "/", settings);
  EXPECT_EQ(scene.device.get("relay_rows"), "16");
  const auto help = test::runCommand(std::string(VL3_BINARY) + " render --help");
  EXPECT_NE(help.out.find("--relay-rows"), std::string::npos) << help.out;
  EXPECT_NE(test::runCommand(std::string(VL3_BINARY) + " --list-backends").out.find("relay"), std::string::npos);
}

// It declares no exchange, so the model's choices and predictions leave it out.
TEST(Relay, TheModelLeavesItOut) {
  const auto modelled = model::modelledAmong(builtinRegistries().compositors.availableNames());
  EXPECT_EQ(std::count(modelled.begin(), modelled.end(), "relay"), 0);
  EXPECT_EQ(std::count(modelled.begin(), modelled.end(), "serial-direct-send"), 1);
  test::expectErrorMentioning([] { model::requireExchange("relay"); }, {"no model for compositor 'relay'"});
}

TEST(Relay, ABadValueNamesTheFlag) {
  for (const std::string value : {"-1", "two", "4x"})
    test::expectErrorMentioning([&] { builtinRegistries().compositors.create("relay", "compositor", rows(value)); },
                                {"--relay-rows"});
}

}  // namespace
}  // namespace vl3
