// `vl3 serve` as a user's browser meets it, on 127.0.0.1 only: the token on every route, the
// Origin check, the snapshot and the still equal to `vl3 render`, camera and scene changes, every
// kind of bad message answered and survived, client limits, the slow reader, and the signals.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <thread>

#include "test_support.hpp"
#include "vl3/image.hpp"
#include "vl3/serve/jpeg.hpp"
#include "websocket_client.hpp"

namespace vl3::serve::test {
namespace {

using nlohmann::json;
using std::chrono::milliseconds;
using std::chrono::seconds;

// A small scene that renders in milliseconds: the tests are about the server, not the render.
const std::vector<std::string> kSceneBase{
    "--input", "synthetic:marschner-lobb:48", "--step", "1", "--backend", "tbb", "--threads", "1"};
const std::vector<std::string> kScene = [] {
  auto args = kSceneBase;
  args.insert(args.end(), {"--size", "160x120"});
  return args;
}();

// The test scene with `extra` flags; a --size among them replaces the scene's.
std::vector<std::string> sceneWith(std::vector<std::string> extra) {
  const bool sized = std::find(extra.begin(), extra.end(), "--size") != extra.end();
  std::vector<std::string> args = sized ? kSceneBase : kScene;
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

std::string withToken(const ServeProcess& server, const std::string& path) {
  return path + (path.find('?') == std::string::npos ? "?" : "&") + "token=" + server.token();
}

std::string joined(const std::vector<std::string>& words) {
  std::string out;
  for (const auto& w : words) out += " '" + w + "'";
  return out;
}

// `vl3 render` of the test scene with `flags`, read back as RGBA bytes.
std::vector<std::uint8_t> renderedPixels(const std::vector<std::string>& flags, int& width, int& height,
                                         const std::string& launcher = "") {
  const std::string out = vl3::test::temporaryPath("serve_render.png");
  const auto result = vl3::test::runCommand(launcher + std::string(VL3_BINARY) + " render" + joined(sceneWith(flags)) +
                                            " --quiet --out " + out);
  EXPECT_EQ(result.exitCode, 0) << result.err;
  return readPngRgba8(out, width, height);
}

std::vector<std::uint8_t> pngPixels(const std::vector<std::uint8_t>& png, int& width, int& height) {
  const std::string path = vl3::test::temporaryPath("serve_received.png");
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  return readPngRgba8(path, width, height);
}

// Frames until a still PNG arrives that reflects the client's message `inputSeq` (any still when
// -1), every frame acknowledged; texts on the way into `texts`.
std::optional<WholeFrame> nextStillPng(WebSocketClient& client, milliseconds timeout, std::int64_t inputSeq = -1,
                                       std::vector<std::string>* texts = nullptr) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto frame =
        client.nextFrame(std::chrono::duration_cast<milliseconds>(deadline - std::chrono::steady_clock::now()), texts);
    if (!frame) return std::nullopt;
    if (frame->header["codec"] == "png" && (inputSeq < 0 || frame->header["input_seq"] == inputSeq)) return frame;
  }
  return std::nullopt;
}

// A connection as a reconnecting client makes it: refused while the server still counts the
// clients that just went away (their close crosses the new connection), for at most 2 s.
std::unique_ptr<WebSocketClient> connect(const ServeProcess& server, const std::string& target) {
  const auto deadline = std::chrono::steady_clock::now() + seconds(2);
  for (;;) {
    try {
      return std::make_unique<WebSocketClient>(server.port(), target);
    } catch (const std::runtime_error& e) {
      if (std::string(e.what()).find("503") == std::string::npos || std::chrono::steady_clock::now() > deadline) throw;
      std::this_thread::sleep_for(milliseconds(10));
    }
  }
}

std::string wsTarget(const ServeProcess& server) { return "/ws?token=" + server.token(); }

TEST(Serve, EveryRouteWantsTheTokenAndOnlyFixedRoutesExist) {
  ServeProcess server(kScene);
  EXPECT_EQ(httpGet(server.port(), "/").status, 401);
  EXPECT_EQ(httpGet(server.port(), "/?token=wrong").status, 403);
  EXPECT_EQ(httpGet(server.port(), "/snapshot.png").status, 401);
  const auto page = httpGet(server.port(), withToken(server, "/"));
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("vl3 viewer"), std::string::npos);
  // The page's own requests carry the token.
  EXPECT_NE(page.body.find("/viewer.js?token=" + server.token()), std::string::npos);
  EXPECT_EQ(httpGet(server.port(), withToken(server, "/viewer.js")).contentType, "text/javascript; charset=utf-8");
  for (const std::string path : {"/etc/passwd", "/../../etc/passwd", "/viewer.js/../../../etc/passwd",
                                 "/%2e%2e/%2e%2e/etc/passwd", "/index.html.bak"})
    EXPECT_EQ(httpGet(server.port(), withToken(server, path)).status, 404) << path;
}

TEST(Serve, ASnapshotEqualsVl3RenderPixelForPixel) {
  ServeProcess server(kScene);
  const auto reply = httpGet(server.port(), withToken(server, "/snapshot.png?azimuth=40&elevation=-15&size=200x150"));
  ASSERT_EQ(reply.status, 200) << reply.body;
  EXPECT_EQ(reply.contentType, "image/png");
  int width = 0, height = 0, w = 0, h = 0;
  const auto served = pngPixels(std::vector<std::uint8_t>(reply.body.begin(), reply.body.end()), width, height);
  const auto rendered = renderedPixels({"--azimuth", "40", "--elevation", "-15", "--size", "200x150"}, w, h);
  EXPECT_EQ(width, 200);
  EXPECT_EQ(height, 150);
  EXPECT_EQ(served, rendered);
  const auto bad = httpGet(server.port(), withToken(server, "/snapshot.png?azimuth=east"));
  EXPECT_EQ(bad.status, 400);
  EXPECT_NE(bad.body.find("azimuth"), std::string::npos);
  EXPECT_EQ(httpGet(server.port(), withToken(server, "/snapshot.png?size=9000x9000")).status, 400);
}

TEST(Serve, AClientGetsTheSceneThenAStillAndACameraMessageMovesTheView) {
  ServeProcess server(kScene);
  WebSocketClient client(server.port(), wsTarget(server));
  const auto scene = client.nextText("scene", seconds(30));
  ASSERT_TRUE(scene.has_value());
  EXPECT_EQ((*scene)["volume"]["dims"], json::array({48, 48, 48}));
  EXPECT_EQ((*scene)["histogram"]["counts"].size(), 256u);
  EXPECT_TRUE((*scene)["scene"]["camera"].contains("eye"));
  auto first = nextStillPng(client, seconds(30));
  ASSERT_TRUE(first.has_value());
  for (const char* key :
       {"seq", "input_seq", "input_wait_s", "send_s", "quality", "codec", "width", "height", "full_width",
        "full_height", "x", "y", "scale", "step", "stages", "predicted_s", "measured_s", "bytes"})
    EXPECT_TRUE(first->header.contains(key)) << key;
  EXPECT_EQ(first->header["quality"], "still");
  EXPECT_EQ(first->header["bytes"], first->image.size());

  client.sendText(R"({"type":"camera","seq":5,"camera":{"azimuth":75,"elevation":30}})");
  auto still = nextStillPng(client, seconds(30), 5);
  ASSERT_TRUE(still.has_value());
  EXPECT_EQ(still->header["input_seq"], 5);
  // The JPEG before this PNG was sent: its send stage is known, from its encode to TCP.
  EXPECT_GT(still->header["send_s"].get<double>(), 0.0);
  EXPECT_LT(still->header["send_s"].get<double>(), 30.0);
  int width = 0, height = 0, w = 0, h = 0;
  const auto served = pngPixels(still->image, width, height);
  const auto rendered = renderedPixels({"--azimuth", "75", "--elevation", "30"}, w, h);
  EXPECT_EQ(served, rendered);
  EXPECT_NE(served, pngPixels(first->image, w, h));
}

TEST(Serve, InteractiveFramesAreJpegAndTheStillFollowsWhenInputStops) {
  ServeProcess server(kScene);
  WebSocketClient client(server.port(), wsTarget(server));
  ASSERT_TRUE(nextStillPng(client, seconds(30)).has_value());
  bool sawInteractive = false;
  for (int i = 0; i < 20; ++i) {
    client.sendText(json{{"type", "camera"}, {"seq", 10 + i}, {"camera", {{"azimuth", 10 * i}}}}.dump());
    std::this_thread::sleep_for(milliseconds(20));
    while (auto message = client.read(milliseconds(1))) {
      if (!message->binary) continue;
      client.sendText(json{{"type", "ack"}, {"seq", message->frame.header["seq"]}}.dump());
      if (message->frame.header["quality"] == "interactive") {
        sawInteractive = true;
        EXPECT_EQ(message->frame.header["codec"], "jpeg");
        int w = 0, h = 0;
        decodeJpeg(message->frame.image, w, h);
        EXPECT_EQ(w, message->frame.header["width"]);
      }
    }
  }
  EXPECT_TRUE(sawInteractive);
  auto still = nextStillPng(client, seconds(30), 29);
  ASSERT_TRUE(still.has_value()) << client.lastError() << "; server: " << server.errorOutput() << " status "
                                 << server.waitExit(milliseconds(500)).value_or(-1);
  EXPECT_EQ(still->header["scale"], 1.0);
}

// The interactive budget follows the input's pace (decision 28): messages about 20 ms apart give
// a budget of 80% of their median gap, well under 80% of 1/15 s (53 ms).
TEST(Serve, TheInteractiveBudgetFollowsTheInputsPace) {
  ServeProcess server(kScene);
  WebSocketClient client(server.port(), wsTarget(server));
  ASSERT_TRUE(nextStillPng(client, seconds(30)).has_value());
  for (int i = 0; i < 30; ++i) {
    client.sendText(json{{"type", "camera"}, {"seq", 100 + i}, {"camera", {{"azimuth", 3 * i}}}}.dump());
    std::this_thread::sleep_for(milliseconds(20));
    while (auto message = client.read(milliseconds(1)))
      if (message->binary) client.sendText(json{{"type", "ack"}, {"seq", message->frame.header["seq"]}}.dump());
  }
  const auto stats = client.nextText("stats", seconds(5));
  ASSERT_TRUE(stats.has_value());
  const double budget = (*stats)["budget_s"].get<double>();
  EXPECT_GE(budget, 0.8 / 60 - 1e-9);
  EXPECT_LT(budget, 0.8 * 0.05) << "the pace (gaps under 50 ms even on a busy machine), not 1/15 s";
}

TEST(Serve, SetChangesTheTransferFunctionAndTheEffects) {
  ServeProcess server(kScene);
  WebSocketClient client(server.port(), wsTarget(server));
  auto before = nextStillPng(client, seconds(30));
  ASSERT_TRUE(before.has_value());
  client.sendText(R"({"type":"set","seq":1,"scene":{"transfer_function":
      {"color":[[0,1,0.2,0.1],[255,0.1,0.9,0.2]],"opacity":[[0,0],[120,0],[255,0.9]]}}})");
  auto recoloured = nextStillPng(client, seconds(30), 1);
  ASSERT_TRUE(recoloured.has_value());
  EXPECT_NE(recoloured->image, before->image);
  int w = 0, h = 0;
  const auto tfPixels = pngPixels(recoloured->image, w, h);
  client.sendText(R"({"type":"set","seq":2,"scene":{"effects":{"mode":"mip"}}})");
  std::vector<std::string> texts;
  auto mip = nextStillPng(client, seconds(30), 2, &texts);
  ASSERT_TRUE(mip.has_value());
  EXPECT_NE(pngPixels(mip->image, w, h), tfPixels);
  // Every client is told the scene changed.
  bool told = false;
  for (const auto& text : texts) {
    const auto message = json::parse(text);
    if (message["type"] == "scene" && message["scene"]["effects"].value("mode", "") == "mip") told = true;
  }
  EXPECT_TRUE(told);
}

TEST(Serve, EveryBadMessageGetsAnErrorNamingItAndTheConnectionGoesOn) {
  ServeProcess server(kScene);
  WebSocketClient client(server.port(), wsTarget(server));
  ASSERT_TRUE(nextStillPng(client, seconds(30)).has_value());
  const std::vector<std::pair<std::string, std::string>> cases{
      {"{oops", "not valid JSON"},
      {R"({"type":"teleport","seq":1})", "teleport"},
      {R"({"type":"camera","seq":1,"camera":{"azimuth":"north"}})", "azimuth"},
      {R"({"type":"camera","seq":1,"camera":{"zoom":2}})", "zoom"},
      {R"({"type":"set","seq":1,"scene":{"step":0}})", "step"},
      {R"({"type":"set","seq":1,"scene":{"size":"99999x10"}})", "size"},
      {R"({"type":"set","seq":1,"scene":{"input":"/etc/passwd"}})", "input"},
      {R"({"type":"set","seq":1,"scene":{"transfer_function":"/etc/passwd"}})", "transfer_function"},
      {R"({"type":"resize","width":5000,"height":5000})", "--max-size"},
      {std::string(70000, ' '), "over the limit"},
  };
  for (const auto& [text, word] : cases) {
    client.sendText(text);
    const auto error = client.nextText("error", seconds(10));
    ASSERT_TRUE(error.has_value()) << text.substr(0, 60);
    EXPECT_NE((*error)["message"].get<std::string>().find(word), std::string::npos)
        << (*error)["message"] << " for " << text.substr(0, 60);
  }
  client.sendBinary({1, 2, 3});
  const auto binary = client.nextText("error", seconds(10));
  ASSERT_TRUE(binary.has_value());
  EXPECT_NE((*binary)["message"].get<std::string>().find("binary"), std::string::npos);
  // Still served: a good message after the bad ones moves the view.
  client.sendText(R"({"type":"camera","seq":77,"camera":{"azimuth":5}})");
  auto still = nextStillPng(client, seconds(30), 77);
  ASSERT_TRUE(still.has_value());
  EXPECT_EQ(still->header["input_seq"], 77);
}

TEST(Serve, RepeatedGarbageClosesThatConnectionOnly) {
  ServeProcess server(kScene);
  WebSocketClient bystander(server.port(), wsTarget(server));
  ASSERT_TRUE(nextStillPng(bystander, seconds(30)).has_value());
  WebSocketClient noisy(server.port(), wsTarget(server));
  for (int i = 0; i < 120 && !noisy.closedByServer(); ++i) {
    noisy.sendText("garbage " + std::to_string(i));
    while (noisy.read(milliseconds(1))) {
    }
  }
  // Drain until the close arrives (bounded).
  for (int i = 0; i < 500 && !noisy.closedByServer(); ++i) noisy.read(milliseconds(20));
  EXPECT_TRUE(noisy.closedByServer());
  bystander.sendText(R"({"type":"camera","seq":3,"camera":{"azimuth":20}})");
  auto still = nextStillPng(bystander, seconds(30), 3);
  ASSERT_TRUE(still.has_value());
  EXPECT_EQ(still->header["input_seq"], 3);
}

TEST(Serve, WebSocketsFromAnotherOriginOrWithoutTheTokenAreRefused) {
  ServeProcess server(sceneWith({"--max-clients", "2"}));
  const std::string own = "http://127.0.0.1:" + std::to_string(server.port());
  EXPECT_EQ(upgradeStatus(server.port(), wsTarget(server), "http://evil.example"), 403);
  EXPECT_EQ(upgradeStatus(server.port(), wsTarget(server), "http://127.0.0.1:1"), 403);
  EXPECT_EQ(upgradeStatus(server.port(), "/ws"), 401);
  EXPECT_EQ(upgradeStatus(server.port(), "/ws?token=nope"), 403);
  EXPECT_EQ(upgradeStatus(server.port(), "/elsewhere?token=" + server.token()), 404);
  WebSocketClient one(server.port(), wsTarget(server), own);
  WebSocketClient two(server.port(), wsTarget(server));
  EXPECT_EQ(upgradeStatus(server.port(), wsTarget(server)), 503);
}

TEST(Serve, RequestHeadersThatNeverFinishTimeOut) {
  ServeProcess server(kScene);
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(server.port());
  ::inet_pton(AF_INET, "127.0.0.1", &address.sin_addr);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  const std::string partial = "GET /?token=" + server.token() + " HTTP/1.1\r\nHost: x\r\n";
  ASSERT_EQ(::send(fd, partial.data(), partial.size(), 0), static_cast<ssize_t>(partial.size()));
  timeval limit{12, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &limit, sizeof limit);
  char byte;
  const auto start = std::chrono::steady_clock::now();
  const ssize_t got = ::recv(fd, &byte, 1, 0);
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ::close(fd);
  EXPECT_EQ(got, 0) << "the server should close the connection";
  EXPECT_LT(waited, 11.0);
  EXPECT_EQ(httpGet(server.port(), withToken(server, "/")).status, 200);
}

TEST(Serve, TwoHundredConnectAndDisconnectCycles) {
  ServeProcess server(kScene);
  for (int i = 0; i < 200; ++i) {
    auto client = connect(server, wsTarget(server));
    if (i % 50 == 0) {
      ASSERT_TRUE(client->nextText("scene", seconds(10)).has_value());
    }
    if (i % 2 == 0) client->close();  // the others just drop the connection
  }
  // No client slot leaked: the server's eight are free again, and serve.
  std::vector<std::unique_ptr<WebSocketClient>> clients;
  for (int i = 0; i < 8; ++i) clients.push_back(connect(server, wsTarget(server)));
  ASSERT_TRUE(nextStillPng(*clients.back(), seconds(30)).has_value()) << clients.back()->lastError();
}

TEST(Serve, AClientThatNeverReadsCostsOnlyItsOwnFrames) {
  ServeProcess server(sceneWith({"--size", "640x480"}));
  WebSocketClient stalled(server.port(), wsTarget(server));  // never reads again
  WebSocketClient driver(server.port(), wsTarget(server));
  ASSERT_TRUE(nextStillPng(driver, seconds(30)).has_value());
  const long before = server.residentKiB();
  const auto start = std::chrono::steady_clock::now();
  int frames = 0, seq = 0;
  while (std::chrono::steady_clock::now() - start < seconds(60)) {
    driver.sendText(json{{"type", "camera"}, {"seq", ++seq}, {"camera", {{"azimuth", seq % 360}}}}.dump());
    if (driver.nextFrame(milliseconds(500))) ++frames;
  }
  const long after = server.residentKiB();
  EXPECT_GT(frames, 60);  // the reading client kept its rate
  EXPECT_LT(after - before, 16 * 1024) << before << " KiB before, " << after << " KiB after";
}

TEST(Serve, SigtermAndSigintEndTheServerCleanly) {
  for (const int signal : {SIGTERM, SIGINT}) {
    ServeProcess server(kScene);
    WebSocketClient client(server.port(), wsTarget(server));
    ASSERT_TRUE(nextStillPng(client, seconds(30)).has_value());
    const auto status = server.stop(signal, milliseconds(2000));
    ASSERT_TRUE(status.has_value()) << "still running 2 s after signal " << signal;
    EXPECT_EQ(*status, 0) << server.errorOutput();
  }
}

TEST(Serve, ANonLoopbackAddressIsWarnedAbout) {
  // 192.0.2.1 (TEST-NET-1) is no interface of this machine: the warning comes, then the bind
  // fails naming the address; nothing listens anywhere but loopback.
  const auto result = vl3::test::runCommand("timeout 60 " + std::string(VL3_BINARY) + " serve" + joined(kScene) +
                                            " --listen 192.0.2.1:0");
  EXPECT_NE(result.exitCode, 0);
  EXPECT_NE(result.err.find("warning: listening on 192.0.2.1, not loopback"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("--listen 192.0.2.1:0: cannot listen"), std::string::npos) << result.err;
}

TEST(Serve, BadFlagsAreRefusedBeforeListening) {
  const auto bad = [](const std::string& flags) {
    return vl3::test::runCommand("timeout 60 " + std::string(VL3_BINARY) + " serve" + joined(kScene) + " " + flags);
  };
  for (const auto& [flags, word] :
       std::vector<std::pair<std::string, std::string>>{{"--listen nowhere", "--listen"},
                                                        {"--listen 127.0.0.1:70000", "--listen"},
                                                        {"--listen 999.1.1.1:0", "--listen"},
                                                        {"--token short --listen 127.0.0.1:0", "--token"},
                                                        {"--target-fps 0 --listen 127.0.0.1:0", "--target-fps"},
                                                        {"--max-clients 0 --listen 127.0.0.1:0", "--max-clients"},
                                                        {"--still gif --listen 127.0.0.1:0", "--still"},
                                                        {"--max-size 0x0 --listen 127.0.0.1:0", "--max-size"}}) {
    const auto result = bad(flags);
    EXPECT_NE(result.exitCode, 0) << flags;
    EXPECT_NE(result.err.find(word), std::string::npos) << flags << ": " << result.err;
  }
}

}  // namespace
}  // namespace vl3::serve::test
