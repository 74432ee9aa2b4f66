// The server's parts without a network: the frame message's framing, the client messages and
// their validation, the interactive/still state machine on a fake clock, the outbox (latest frame
// wins), the quality chooser against a known cost, and JPEG's round trip.
#include <gtest/gtest.h>

#include <cmath>

#include "test_support.hpp"
#include "vl3/error.hpp"
#include "vl3/serve/client_message.hpp"
#include "vl3/serve/http_server.hpp"
#include "vl3/serve/interaction.hpp"
#include "vl3/serve/jpeg.hpp"
#include "vl3/serve/outbox.hpp"
#include "vl3/serve/view_server.hpp"
#include "vl3/serve/wire.hpp"

namespace vl3::serve {
namespace {

using nlohmann::json;
using std::chrono::milliseconds;
using vl3::test::expectErrorMentioning;

TEST(ServeWire, PrefixIsLittleEndianLengthThenHeader) {
  const json header{{"seq", 7}, {"codec", "jpeg"}};
  const auto prefix = framePrefix(header);
  const std::string text = header.dump();
  ASSERT_EQ(prefix.size(), 4 + text.size());
  EXPECT_EQ(prefix[0], text.size() & 0xFF);
  EXPECT_EQ(prefix[1], (text.size() >> 8) & 0xFF);
  EXPECT_EQ(prefix[2], 0);
  EXPECT_EQ(prefix[3], 0);
  EXPECT_EQ(std::string(prefix.begin() + 4, prefix.end()), text);
}

TEST(ServeWire, AFrameReadsBackAndATruncatedOneIsRefused) {
  const json header{{"seq", 300}, {"width", 640}};
  auto bytes = framePrefix(header);
  const std::vector<std::uint8_t> image{1, 2, 3, 250};
  bytes.insert(bytes.end(), image.begin(), image.end());
  const FrameMessage message = parseFrameMessage(bytes);
  EXPECT_EQ(message.header, header);
  EXPECT_EQ(message.image, image);
  const std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + 10);
  expectErrorMentioning([&] { parseFrameMessage(cut); }, {"runs past"});
  expectErrorMentioning([&] { parseFrameMessage(std::vector<std::uint8_t>{1, 0}); }, {"4-byte"});
}

TEST(ServeMessages, EachTypeParses) {
  auto camera = parseClientMessage(R"({"type":"camera","seq":3,"camera":{"azimuth":40}})");
  EXPECT_EQ(camera.type, ClientMessageType::Camera);
  EXPECT_EQ(camera.seq, 3);
  EXPECT_EQ(camera.change["camera"]["azimuth"], 40);
  auto set = parseClientMessage(R"({"type":"set","seq":4,"scene":{"step":0.7}})");
  EXPECT_EQ(set.type, ClientMessageType::Set);
  EXPECT_EQ(set.change["step"], 0.7);
  EXPECT_EQ(parseClientMessage(R"({"type":"ack","seq":9})").seq, 9);
  auto resize = parseClientMessage(R"({"type":"resize","width":320,"height":200})");
  EXPECT_EQ(resize.change["size"], "320x200");
}

TEST(ServeMessages, BadMessagesNameWhatIsWrong) {
  expectErrorMentioning([] { parseClientMessage("{not json"); }, {"not valid JSON"});
  expectErrorMentioning([] { parseClientMessage("\"text\""); }, {"object"});
  expectErrorMentioning([] { parseClientMessage(R"({"type":"fly","seq":1})"); }, {"unknown type 'fly'"});
  expectErrorMentioning([] { parseClientMessage(R"({"seq":1})"); }, {"'type'"});
  expectErrorMentioning([] { parseClientMessage(R"({"type":"camera","seq":1,"camera":{},"x":1})"); },
                        {"unknown key 'x'"});
  expectErrorMentioning([] { parseClientMessage(R"({"type":"camera","seq":-1,"camera":{}})"); }, {"'seq'"});
  expectErrorMentioning([] { parseClientMessage(R"({"type":"camera","seq":1,"camera":5})"); }, {"'camera'"});
  expectErrorMentioning([] { parseClientMessage(R"({"type":"resize","width":0,"height":5})"); }, {"'width'"});
  expectErrorMentioning([] { parseClientMessage(std::string(kMaxClientMessageBytes + 1, ' ')); }, {"over the limit"});
  // Invalid UTF-8 inside a string.
  expectErrorMentioning([] { parseClientMessage("{\"type\":\"set\",\"seq\":1,\"scene\":{\"x\":\"\xff\"}}"); },
                        {"UTF-8"});
}

Scene sampleScene() {
  Scene scene;
  scene.input = "synthetic:marschner-lobb:32";
  scene.width = 64;
  scene.height = 48;
  return scene;
}

Scene applied(const Scene& scene, const std::string& text, const LiveLimits& limits = {}) {
  return applyClientMessage(scene, parseClientMessage(text), limits);
}

TEST(ServeMessages, ChangesApplyThroughTheSceneTable) {
  const Scene scene = sampleScene();
  EXPECT_EQ(applied(scene, R"({"type":"camera","seq":1,"camera":{"azimuth":55,"fov":40}})").camera.azimuth, 55);
  const Scene stepped = applied(scene, R"({"type":"set","seq":2,"scene":{"step":0.25,"early_termination":0.9}})");
  EXPECT_EQ(stepped.step, 0.25);
  EXPECT_EQ(stepped.earlyTermination, 0.9);
  const Scene mip = applied(scene, R"({"type":"set","seq":3,"scene":{"effects":{"mode":"mip"}}})");
  EXPECT_EQ(mip.effects.mode, RayMode::MaximumIntensity);
  const Scene tf = applied(scene, R"({"type":"set","seq":4,"scene":{"transfer_function":
      {"color":[[0,1,0,0],[1,0,0,1]],"opacity":[[0,0],[1,1]]}}})");
  ASSERT_TRUE(tf.transferFunction.has_value());
  const Scene resized = applied(scene, R"({"type":"resize","width":300,"height":200})");
  EXPECT_EQ(resized.width, 300);
  EXPECT_EQ(resized.height, 200);
}

TEST(ServeMessages, OutOfRangeOrForbiddenValuesAreRefusedAndChangeNothing) {
  const Scene scene = sampleScene();
  expectErrorMentioning([&] { applied(scene, R"({"type":"set","seq":1,"scene":{"step":0.001}})"); }, {"step"});
  expectErrorMentioning([&] { applied(scene, R"({"type":"set","seq":1,"scene":{"step":-1}})"); }, {"step"});
  expectErrorMentioning([&] { applied(scene, R"({"type":"set","seq":1,"scene":{"step":"fine"}})"); }, {"step"});
  expectErrorMentioning([&] { applied(scene, R"({"type":"set","seq":1,"scene":{"early_termination":2}})"); },
                        {"early_termination"});
  expectErrorMentioning([&] { applied(scene, R"({"type":"set","seq":1,"scene":{"input":"/etc/passwd"}})"); },
                        {"unknown key 'input'"});
  expectErrorMentioning([&] { applied(scene, R"({"type":"set","seq":1,"scene":{"out":"x.png"}})"); },
                        {"unknown key 'out'"});
  expectErrorMentioning(
      [&] { applied(scene, R"({"type":"set","seq":1,"scene":{"transfer_function":"/etc/passwd"}})"); },
      {"transfer_function", "path"});
  expectErrorMentioning([&] { applied(scene, R"({"type":"camera","seq":1,"camera":{"step":1}})"); },
                        {"unknown key 'camera.step'"});
  expectErrorMentioning([&] { applied(scene, R"({"type":"camera","seq":1,"camera":{"fov":500}})"); }, {"fov"});
  expectErrorMentioning([&] { applied(scene, R"({"type":"set","seq":1,"scene":{"effects":{"mode":"x"}}})"); },
                        {"effects.mode"});
  const LiveLimits limits{640, 480};
  expectErrorMentioning([&] { applied(scene, R"({"type":"resize","width":1000,"height":200})", limits); },
                        {"size", "--max-size"});
  // A refused change leaves the scene as it was: applySceneChange changes it in place, and a
  // valid key read before the bad one must not stay applied.
  Scene view = sampleScene();
  expectErrorMentioning(
      [&] { applySceneChange(view, json::parse(R"({"step":0.5,"camera":{"fov":500}})"), "message", liveSceneKeys()); },
      {"fov"});
  EXPECT_EQ(view.step, 1.0);
}

TEST(ServeMessages, SnapshotQueryTakesSceneKeysAsFlagsDo) {
  const Scene scene = sampleScene();
  const Scene changed = sceneWithQuery(scene, {{"token", "x"}, {"azimuth", "12.5"}, {"size", "80x60"}}, {});
  EXPECT_EQ(changed.camera.azimuth, 12.5);
  EXPECT_EQ(changed.width, 80);
  expectErrorMentioning([&] { sceneWithQuery(scene, {{"input", "/etc/passwd"}}, {}); }, {"'input'"});
  expectErrorMentioning(
      [&] {
        sceneWithQuery(scene, {{"transfer_function", "/etc/passwd"}}, {});
      },
      {"'transfer_function'"});
  expectErrorMentioning([&] { sceneWithQuery(scene, {{"azimuth", "east"}}, {}); }, {"azimuth"});
}

TEST(ServeInteraction, InteractiveWhileInputComesThenOneStill) {
  InteractionState state(milliseconds(150));
  const Clock::time_point t0 = Clock::time_point() + std::chrono::hours(1);
  EXPECT_FALSE(state.next(t0).has_value());  // nothing changed
  EXPECT_FALSE(state.untilStill(t0).has_value());
  state.input(t0);
  EXPECT_EQ(state.next(t0 + milliseconds(5)), Quality::Interactive);
  EXPECT_FALSE(state.next(t0 + milliseconds(10)).has_value());  // no new input: wait for the still
  EXPECT_EQ(*state.untilStill(t0 + milliseconds(10)), milliseconds(140));
  state.input(t0 + milliseconds(100));
  EXPECT_EQ(state.next(t0 + milliseconds(120)), Quality::Interactive);
  EXPECT_FALSE(state.next(t0 + milliseconds(249)).has_value());
  EXPECT_EQ(state.next(t0 + milliseconds(250)), Quality::Still);
  EXPECT_FALSE(state.next(t0 + milliseconds(400)).has_value());  // one still only
  EXPECT_FALSE(state.untilStill(t0 + milliseconds(400)).has_value());
}

TEST(ServeInteraction, AQuietChangeAndANewClientGetAStillAtOnce) {
  InteractionState state(milliseconds(150));
  const Clock::time_point t0 = Clock::time_point() + std::chrono::hours(1);
  state.owe(t0);
  EXPECT_EQ(state.next(t0), Quality::Still);
  state.input(t0 + milliseconds(10));
  // Rendering took longer than the settle time: the change is shown at full quality.
  EXPECT_EQ(state.next(t0 + milliseconds(500)), Quality::Still);
  EXPECT_FALSE(state.next(t0 + milliseconds(600)).has_value());
}

TEST(ServeInteraction, ThePaceIsTheMedianGapOfTheGestureUnderWay) {
  InteractionState state(milliseconds(150));
  const Clock::time_point t0 = Clock::time_point() + std::chrono::hours(1);
  state.input(t0);
  state.input(t0 + milliseconds(16));
  state.input(t0 + milliseconds(32));
  EXPECT_FALSE(state.inputInterval().has_value());  // two gaps only
  state.input(t0 + milliseconds(80));               // one slow gap of 48 ms
  EXPECT_EQ(*state.inputInterval(), milliseconds(16));
  state.input(t0 + milliseconds(90));
  EXPECT_EQ(*state.inputInterval(), milliseconds(16));  // the median of 16, 16, 48, 10
  // A pause of the settle time starts a new gesture whose pace is not yet known.
  state.input(t0 + milliseconds(300));
  EXPECT_FALSE(state.inputInterval().has_value());
  for (int i = 1; i <= 20; ++i) state.input(t0 + milliseconds(300 + 40 * i));
  EXPECT_EQ(*state.inputInterval(), milliseconds(40));
}

TEST(ServeInteraction, TheBudgetIsTheShorterOfTheFrameRateAndThePace) {
  EXPECT_DOUBLE_EQ(interactiveBudget(15, std::nullopt), 0.8 / 15);
  EXPECT_DOUBLE_EQ(interactiveBudget(15, milliseconds(200)), 0.8 / 15);  // slow input: the frame rate rules
  EXPECT_DOUBLE_EQ(interactiveBudget(15, milliseconds(25)), 0.8 * 0.025);
  EXPECT_DOUBLE_EQ(interactiveBudget(15, milliseconds(2)), 0.8 / 60);  // never below 1/60 s
  EXPECT_DOUBLE_EQ(interactiveBudget(100, milliseconds(25)), 0.8 / 100);
}

std::shared_ptr<const OutgoingFrame> frameNumbered(std::int64_t seq) {
  auto frame = std::make_shared<OutgoingFrame>();
  frame->header = {{"seq", seq}};
  return frame;
}

TEST(ServeOutbox, LatestFrameWinsAndAtMostTwoAreInFlight) {
  Outbox outbox;
  outbox.offerFrame(frameNumbered(1));
  EXPECT_EQ(outbox.next()->frame->header["seq"], 1);
  outbox.offerFrame(frameNumbered(2));
  EXPECT_EQ(outbox.next()->frame->header["seq"], 2);
  outbox.offerFrame(frameNumbered(3));
  EXPECT_FALSE(outbox.next().has_value());  // two unacknowledged
  outbox.offerFrame(frameNumbered(4));      // replaces 3
  EXPECT_EQ(outbox.framesDropped(), 1);
  outbox.acknowledge(1);
  EXPECT_EQ(outbox.next()->frame->header["seq"], 4);
  EXPECT_FALSE(outbox.next().has_value());
  outbox.acknowledge(4);
  EXPECT_EQ(outbox.inFlight(), 0u);
}

std::string textNumbered(std::size_t i) {
  std::string text = "t";
  text += std::to_string(i);  // appended apart: GCC 12 warns of "t" + std::to_string(i) (-Wrestrict)
  return text;
}

TEST(ServeOutbox, TextsGoFirstAndTheirQueueIsBounded) {
  Outbox outbox;
  outbox.offerFrame(frameNumbered(1));
  for (std::size_t i = 0; i < kMaxQueuedTexts + 5; ++i) outbox.pushText(textNumbered(i));
  EXPECT_EQ(outbox.textsDropped(), 5);
  for (std::size_t i = 0; i < kMaxQueuedTexts; ++i) EXPECT_EQ(outbox.next()->text, textNumbered(i));
  EXPECT_EQ(outbox.next()->frame->header["seq"], 1);
}

TEST(ServeQuality, TheFitRecoversAKnownCostAndTheChoiceMeetsTheBudget) {
  // seconds = 2 ms + 10 ns per pixel + 2 ns per sample, measured exactly.
  const auto cost = [](double pixels, double samples) { return 0.002 + 1e-8 * pixels + 2e-9 * samples; };
  QualityChooser chooser;
  const double samplesPerPixel = 300;
  for (const double scale : {1.0, 0.5, 0.75, 0.25, 0.6, 0.9, 0.4})
    for (const double stepFactor : {1.0, 2.0}) {
      const double pixels = 1280.0 * 720 * scale * scale;
      const double samples = pixels * samplesPerPixel / stepFactor;
      chooser.record(pixels, samples, cost(pixels, samples));
    }
  EXPECT_NEAR(chooser.predict(1e6, 3e8), cost(1e6, 3e8), 1e-6);
  const QualityChoice choice = chooser.choose(1280, 720, samplesPerPixel, 0.05);
  // Full size costs 0.56 s, 0.75 0.32 s, 0.5 0.14 s, 0.5 at twice the step 0.073 s, 0.375 at
  // twice the step 0.042 s: the first within 50 ms.
  EXPECT_EQ(choice.scale, 0.375);
  EXPECT_EQ(choice.stepFactor, 2.0);
  EXPECT_LE(choice.predictedSeconds, 0.05);
  EXPECT_NEAR(choice.predictedSeconds, cost(1280.0 * 720 * 0.140625, 1280.0 * 720 * 0.140625 * 150), 1e-6);
}

TEST(ServeQuality, WithoutFramesTheFirstChoiceIsFullQuality) {
  const QualityChooser chooser;
  const QualityChoice choice = chooser.choose(1920, 1080, 500, 0.01);
  EXPECT_EQ(choice.scale, 1.0);
  EXPECT_EQ(choice.stepFactor, 1.0);
}

double psnr(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  double squared = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (i % 4 == 3) continue;  // alpha: JPEG has none
    const double d = static_cast<double>(a[i]) - b[i];
    squared += d * d;
    ++n;
  }
  return 10 * std::log10(255.0 * 255.0 / (squared / static_cast<double>(n)));
}

TEST(ServeJpeg, ARenderedFrameRoundTripsAbove35DecibelsAtQuality90) {
  const Volume volume = vl3::test::deviceTestVolume({48, 40, 36});
  const Camera camera = orbitCamera(volume.geometry(), 30, 20, 4.0 / 3.0);
  const Image image =
      vl3::test::renderVolume(vl3::test::fastestBackend(), volume, camera, vl3::test::deviceTestRamp(), 320, 240);
  ASSERT_GT(vl3::test::coveredPixels(image), 320 * 240 / 10);  // the image shows something
  const auto rgba = toRgba8(image, glm::vec3(0.1f, 0.1f, 0.15f));
  JpegEncoder encoder;
  const auto still = encoder.encode(rgba.data(), 320, 240, 90, ChromaSubsampling::Full);
  const auto interactive = encoder.encode(rgba.data(), 320, 240, 50, ChromaSubsampling::Quarter);
  EXPECT_LT(interactive.size(), still.size());
  int width = 0, height = 0;
  const auto decoded = decodeJpeg(still, width, height);
  EXPECT_EQ(width, 320);
  EXPECT_EQ(height, 240);
  EXPECT_GE(psnr(rgba, decoded), 35.0);
  expectErrorMentioning(
      [] {
        int w, h;
        decodeJpeg({1, 2, 3}, w, h);
      },
      {"JPEG"});
}

TEST(ServeSecurity, TokensCompareWholeAndRandomOnesDiffer) {
  EXPECT_TRUE(sameSecret("abcdefabcdefabcd", "abcdefabcdefabcd"));
  EXPECT_FALSE(sameSecret("abcdefabcdefabcd", "abcdefabcdefabce"));
  EXPECT_FALSE(sameSecret("abcdefabcdefabcd", "abcdefabcdefabc"));
  EXPECT_FALSE(sameSecret("", "a"));
  const std::string a = randomToken(), b = randomToken();
  EXPECT_EQ(a.size(), 32u);
  EXPECT_NE(a, b);
  EXPECT_TRUE(isLoopback("127.0.0.1"));
  EXPECT_TRUE(isLoopback("::1"));
  EXPECT_FALSE(isLoopback("0.0.0.0"));
}

}  // namespace
}  // namespace vl3::serve
