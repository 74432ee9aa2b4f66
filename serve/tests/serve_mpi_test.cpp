// `mpiexec -n 3 vl3 serve`: rank 0 serves and every rank renders and composites each frame; the
// still equals `mpiexec -n 3 vl3 render`'s image, SIGTERM ends every rank, a failing rank ends
// all, and one that fails while clients watch tells them why first.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "test_support.hpp"
#include "vl3/image.hpp"
#include "vl3/serve/jpeg.hpp"
#include "websocket_client.hpp"

namespace vl3::serve::test {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

const std::vector<std::string> kLauncher{VL3_MPIEXEC, "--oversubscribe", "-n", "3"};
const std::vector<std::string> kScene{"--input",      "synthetic:marschner-lobb:48",
                                      "--size",       "160x120",
                                      "--step",       "1",
                                      "--backend",    "tbb",
                                      "--threads",    "1",
                                      "--compositor", "radix-k"};

std::string joined(const std::vector<std::string>& words) {
  std::string out;
  for (const auto& w : words) out += " '" + w + "'";
  return out;
}

std::optional<WholeFrame> stillReflecting(WebSocketClient& client, std::int64_t inputSeq, milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto frame =
        client.nextFrame(std::chrono::duration_cast<milliseconds>(deadline - std::chrono::steady_clock::now()));
    if (!frame) return std::nullopt;
    if (frame->header["codec"] == "png" && frame->header["input_seq"] == inputSeq) return frame;
  }
  return std::nullopt;
}

// The processes whose parent is `pid` (mpiexec's ranks), from /proc.
std::vector<pid_t> childrenOf(pid_t pid) {
  std::vector<pid_t> children;
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    std::ifstream stat(entry.path() / "stat");
    std::string line;
    if (!std::getline(stat, line)) continue;
    const auto close = line.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 2));
    char state = 0;
    pid_t parent = 0;
    if (rest >> state >> parent && parent == pid && state != 'Z')
      children.push_back(static_cast<pid_t>(std::stol(entry.path().filename().string())));
  }
  return children;
}

TEST(ServeMpi, EveryRankRendersAndTheStillEqualsTheMpiRender) {
  ServeProcess server(kScene, kLauncher);
  WebSocketClient client(server.port(), "/ws?token=" + server.token());
  const auto scene = client.nextText("scene", seconds(60));
  ASSERT_TRUE(scene.has_value());
  EXPECT_EQ((*scene)["ranks"], 3);
  client.sendText(R"({"type":"camera","seq":4,"camera":{"azimuth":-50,"elevation":35}})");
  const auto still = stillReflecting(client, 4, seconds(60));
  ASSERT_TRUE(still.has_value()) << client.lastError() << server.errorOutput();
  EXPECT_EQ(still->header["ranks"], 3);
  const std::string received = vl3::test::temporaryPath("serve_mpi_still.png");
  std::ofstream(received, std::ios::binary)
      .write(reinterpret_cast<const char*>(still->image.data()), static_cast<std::streamsize>(still->image.size()));
  const std::string rendered = vl3::test::temporaryPath("serve_mpi_render.png");
  const auto result = vl3::test::runCommand("OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" +
                                            joined(kLauncher) + " " + VL3_BINARY + " render" + joined(kScene) +
                                            " --azimuth -50 --elevation 35 --quiet --out " + rendered);
  ASSERT_EQ(result.exitCode, 0) << result.err;
  int w1 = 0, h1 = 0, w2 = 0, h2 = 0;
  EXPECT_EQ(readPngRgba8(received, w1, h1), readPngRgba8(rendered, w2, h2));
  // SIGTERM to every rank, as a batch scheduler sends it: rank 0 tells the others to stop, all
  // finalise and exit 0 within 2 s, and so does mpiexec. (A signal to mpiexec itself starts its
  // own teardown, which kills the ranks: docs/streaming.md.)
  const auto ranks = childrenOf(server.pid());
  ASSERT_EQ(ranks.size(), 3u);
  for (const pid_t rank : ranks) ::kill(rank, SIGTERM);
  const auto signalled = std::chrono::steady_clock::now();
  while (!childrenOf(server.pid()).empty() && std::chrono::steady_clock::now() - signalled < seconds(5))
    std::this_thread::sleep_for(milliseconds(10));
  const double ranksGone = std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  EXPECT_LT(ranksGone, 2.0);
  const auto status = server.waitExit(milliseconds(5000));
  ASSERT_TRUE(status.has_value()) << "mpiexec still running 5 s after its ranks got SIGTERM";
  EXPECT_EQ(*status, 0) << server.errorOutput();
}

// A still's JPEG comes as every rank's piece (the ranks that hold rows of the final image), which
// cover the frame exactly once; drawn at their places they are within 35 dB of the PNG still.
TEST(ServeMpi, EachRankEncodesItsRowsAndThePiecesMakeTheFrame) {
  const std::vector<std::tuple<std::string, int, std::size_t>> runs = {{"radix-k", 2, 2},
                                                                       {"radix-k", 4, 4},
                                                                       {"parallel-direct-send", 3, 3},
                                                                       {"binary-swap", 3, 2},
                                                                       {"serial-direct-send", 3, 1}};
  for (const auto& [compositor, ranks, holders] : runs) {
    std::vector<std::string> scene = kScene;
    scene.back() = compositor;
    ServeProcess server(scene, {VL3_MPIEXEC, "--oversubscribe", "-n", std::to_string(ranks)});
    WebSocketClient client(server.port(), "/ws?token=" + server.token());
    client.sendText(R"({"type":"camera","seq":2,"camera":{"azimuth":70,"elevation":-20}})");
    std::optional<WholeFrame> jpeg, png;
    const auto deadline = std::chrono::steady_clock::now() + seconds(60);
    while (!png && std::chrono::steady_clock::now() < deadline) {
      auto frame = client.nextFrame(seconds(60));
      ASSERT_TRUE(frame.has_value()) << compositor << " " << ranks << ": " << server.errorOutput();
      if (frame->header["input_seq"] != 2 || frame->header["quality"] != "still") continue;
      (frame->header["codec"] == "jpeg" ? jpeg : png) = std::move(frame);
    }
    ASSERT_TRUE(jpeg && png) << compositor << " " << ranks;
    const int width = 160, height = 120;
    EXPECT_EQ(jpeg->pieces.size(), holders) << compositor << " " << ranks;
    std::vector<int> covered(static_cast<std::size_t>(width) * height, 0);
    std::vector<std::uint8_t> drawn(static_cast<std::size_t>(width) * height * 4, 0);
    for (const auto& piece : jpeg->pieces) {
      const int x0 = piece.header["x"], y0 = piece.header["y"];
      int w = 0, h = 0;
      const auto rgba = decodeJpeg(piece.image, w, h);
      ASSERT_EQ(w, piece.header["width"].get<int>());
      ASSERT_EQ(h, piece.header["height"].get<int>());
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const std::size_t at = static_cast<std::size_t>(y0 + y) * width + (x0 + x);
          ++covered[at];
          std::copy_n(&rgba[(static_cast<std::size_t>(y) * w + x) * 4], 4, &drawn[at * 4]);
        }
    }
    EXPECT_TRUE(std::all_of(covered.begin(), covered.end(), [](int n) { return n == 1; }))
        << compositor << " " << ranks << ": the pieces do not cover the frame exactly once";
    ASSERT_EQ(png->pieces.size(), 1u);  // every rank's rows joined into one PNG on rank 0
    const std::string path = vl3::test::temporaryPath("serve_mpi_pieces.png");
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(png->image.data()), static_cast<std::streamsize>(png->image.size()));
    int w = 0, h = 0;
    const auto still = readPngRgba8(path, w, h);
    double squared = 0;
    for (std::size_t i = 0; i < still.size(); ++i)
      if (i % 4 != 3) squared += std::pow(static_cast<double>(still[i]) - drawn[i], 2);
    const double psnr = 10 * std::log10(255.0 * 255.0 / (squared / (static_cast<double>(still.size()) * 3 / 4)));
    EXPECT_GE(psnr, 35.0) << compositor << " " << ranks;
  }
}

TEST(ServeMpi, AFailingRankEndsEveryRankWithItsMessage) {
  const auto start = std::chrono::steady_clock::now();
  const auto result = vl3::test::runCommand(
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 VL3_FAULT_RANK=2 VL3_FAULT_PHASE=render timeout 60" +
      joined(kLauncher) + " " + VL3_BINARY + " serve" + joined(kScene) + " --listen 127.0.0.1:0");
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_NE(result.exitCode, 0);
  EXPECT_NE(result.exitCode, 124) << "still running after 60 s";
  EXPECT_NE(result.err.find("rank 2"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("injected fault"), std::string::npos) << result.err;
  EXPECT_EQ(result.out.find("serving at"), std::string::npos) << "a server that cannot render announced itself";
  EXPECT_LT(took, 30.0);
}

TEST(ServeMpi, ARankThatFailsWhileServingTellsTheClientsAndEndsEveryRank) {
  // Rank 1 renders the first frame, then fails, as a device lost mid-run would.
  ::setenv("VL3_FAULT_RANK", "1", 1);
  ::setenv("VL3_FAULT_PHASE", "render", 1);
  ::setenv("VL3_FAULT_AFTER", "1", 1);
  ServeProcess server(kScene, kLauncher);
  for (const char* name : {"VL3_FAULT_RANK", "VL3_FAULT_PHASE", "VL3_FAULT_AFTER"}) ::unsetenv(name);
  WebSocketClient client(server.port(), "/ws?token=" + server.token());  // owed a still: it fails
  const auto error = client.nextText("error", seconds(30));
  ASSERT_TRUE(error.has_value()) << server.errorOutput();
  const std::string message = (*error)["message"];
  for (const char* word : {"rank 1", "injected fault", "server stops"})
    EXPECT_NE(message.find(word), std::string::npos) << word << " in: " << message;
  const auto status = server.waitExit(seconds(10));
  ASSERT_TRUE(status.has_value()) << "ranks still running 10 s after the failure";
  EXPECT_NE(*status, 0);
}

}  // namespace
}  // namespace vl3::serve::test
