// vl3 serve under a client that orbits: a camera message every 16 ms, every frame acknowledged,
// for SECONDS; then the still after the last input, and TurboJPEG's encode of a 1920x1080 frame.
// Prints delivered frames per second, input-to-frame latency (p50, p95), the server's overhead
// (latency less render and composite, p95) split into the wait for the frame in progress, the
// copy to 8 bits and the encode, and the rest (transit), bytes per frame, and the still's delay.
// With a wall (SERVE_ARGS with --wall), a client per tile reads its pieces and acknowledges
// them; it reports the frames every tile showed (swaps) per second while orbiting, and stills
// per second (a camera message, then the still on every tile, in turn).
// usage: vl3_bench_serve SECONDS [--mpi N] -- SERVE_ARGS...   (docs/streaming.md, Benchmarks)
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "vl3/image.hpp"
#include "vl3/serve/jpeg.hpp"
#include "websocket_client.hpp"

using namespace vl3::serve;
using namespace vl3::serve::test;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

namespace {

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(p * static_cast<double>(values.size() - 1) + 0.5)];
}

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

double stage(const nlohmann::json& header, const char* name) {
  return header["stages"].contains(name) ? header["stages"][name].get<double>() : 0.0;
}

// Median seconds of TurboJPEG's interactive encode of the server's 1920x1080 snapshot.
double encodeSeconds(const ServeProcess& server) {
  const auto reply =
      httpGet(server.port(), "/snapshot.png?size=1920x1080&token=" + server.token(), milliseconds(120000));
  const std::string path = "/tmp/vl3_bench_serve_1080p.png";
  std::FILE* file = std::fopen(path.c_str(), "wb");
  std::fwrite(reply.body.data(), 1, reply.body.size(), file);
  std::fclose(file);
  int width = 0, height = 0;
  const auto rgba = vl3::readPngRgba8(path, width, height);
  JpegEncoder encoder;
  std::vector<double> times;
  for (int i = 0; i < 15; ++i) {
    const auto start = Clock::now();
    encoder.encode(rgba.data(), width, height, 50, ChromaSubsampling::Quarter);
    times.push_back(seconds(Clock::now() - start));
  }
  return percentile(times, 0.5);
}

// A wall's tile as its page behaves: every piece read, each frame acknowledged once whole, the
// swaps counted; on a thread of its own until stopped.
class TileReader {
 public:
  TileReader(const ServeProcess& server, const std::string& address)
      : client_(server.port(), "/ws?token=" + server.token() + "&tile=" + address), thread_([this] { run(); }) {}
  ~TileReader() {
    stop_ = true;
    thread_.join();
  }
  long swaps() const { return swaps_; }
  std::int64_t lastSwap() const { return lastSwap_; }

 private:
  void run() {
    while (!stop_) {
      auto message = client_.read(milliseconds(50));
      if (!message) continue;
      if (!message->binary) {
        const auto text = nlohmann::json::parse(message->text);
        if (text.value("type", "") == "swap") {
          ++swaps_;
          lastSwap_ = text["seq"].get<std::int64_t>();
        }
        continue;
      }
      const auto& header = message->frame.header;
      if (header["piece"].get<int>() + 1 >= header["pieces"].get<int>())
        client_.sendText(nlohmann::json{{"type", "ack"}, {"seq", header["seq"]}}.dump());
    }
  }
  WebSocketClient client_;
  std::atomic<bool> stop_{false};
  std::atomic<long> swaps_{0};
  std::atomic<std::int64_t> lastSwap_{-1};
  std::thread thread_;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: vl3_bench_serve SECONDS [--mpi N] -- SERVE_ARGS...\n";
    return 2;
  }
  const double duration = std::stod(argv[1]);
  std::vector<std::string> launcher, args;
  int i = 2;
  if (std::string(argv[i]) == "--mpi") {
    launcher = {"mpiexec", "--oversubscribe", "--bind-to", "none", "-n", argv[i + 1]};
    i += 2;
  }
  if (i < argc && std::string(argv[i]) == "--") ++i;
  for (; i < argc; ++i) args.push_back(argv[i]);

  ServeProcess server(args, launcher);
  WebSocketClient client(server.port(), "/ws?token=" + server.token());
  const auto scene = client.nextText("scene", milliseconds(60000));
  std::vector<std::unique_ptr<TileReader>> tiles;
  if (scene && (*scene)["wall"].is_object())
    for (const auto& tile : (*scene)["wall"]["tiles"])
      tiles.push_back(std::make_unique<TileReader>(
          server, std::to_string(tile["tile"][0].get<int>()) + "," + std::to_string(tile["tile"][1].get<int>())));
  client.nextFrame(milliseconds(60000));  // the first still
  const auto swapsBefore = [&] {
    long least = tiles.empty() ? 0 : tiles.front()->swaps();
    for (const auto& t : tiles) least = std::min(least, t->swaps());
    return least;
  };
  const long wallSwapsAtStart = swapsBefore();

  std::map<std::int64_t, Clock::time_point> sent;
  std::vector<double> latency, overhead, ownOverhead, waited, encoding, transit, bytes, scales, steps;
  int frames = 0;
  std::int64_t seq = 0, lastReflected = 0;
  const auto start = Clock::now();
  auto nextInput = start;
  while (Clock::now() - start < std::chrono::duration<double>(duration)) {
    if (Clock::now() >= nextInput) {
      ++seq;
      sent[seq] = Clock::now();
      client.sendText(nlohmann::json{{"type", "camera"}, {"seq", seq}, {"camera", {{"azimuth", 2.0 * seq}}}}.dump());
      nextInput += milliseconds(16);
    }
    const auto wait = std::max(milliseconds(1), std::chrono::duration_cast<milliseconds>(nextInput - Clock::now()));
    auto message = client.read(wait);
    if (!message || !message->binary) continue;
    const auto& header = message->frame.header;
    if (header["piece"].get<int>() + 1 < header["pieces"].get<int>()) continue;  // the frame's last piece counts
    client.sendText(nlohmann::json{{"type", "ack"}, {"seq", header["seq"]}}.dump());
    ++frames;
    bytes.push_back(header["frame_bytes"].get<double>());
    if (header["quality"] == "interactive") {
      scales.push_back(header["scale"].get<double>());
      steps.push_back(header["step"].get<double>());
    }
    const std::int64_t reflected = header["input_seq"].get<std::int64_t>();
    if (reflected > lastReflected && sent.count(reflected)) {
      const double l = seconds(Clock::now() - sent[reflected]);
      const double renderAndComposite =
          stage(header, "render") + stage(header, "readback") + stage(header, "network") + stage(header, "blend");
      const double queued = header.value("input_wait_s", 0.0);
      latency.push_back(l);
      overhead.push_back(l - renderAndComposite);
      waited.push_back(queued);
      ownOverhead.push_back(l - renderAndComposite - queued);
      const double copyAndEncode = header["measured_s"].get<double>() - renderAndComposite;  // the copy and the encode
      encoding.push_back(copyAndEncode);
      transit.push_back(l - renderAndComposite - queued - copyAndEncode);
      lastReflected = reflected;
    }
  }
  const double elapsed = seconds(Clock::now() - start);
  const long wallSwaps = swapsBefore() - wallSwapsAtStart;
  // The still: from the last input to the PNG that reflects it, less one full render.
  const auto lastInput = sent[seq];
  double stillDelay = -1, stillRender = 0, stillEncode = 0, stillStream = 0, stillBusy = 0;
  for (;;) {
    auto frame = client.nextFrame(milliseconds(30000));
    if (!frame) break;
    if (frame->header["quality"] == "still" && frame->header["input_seq"] == seq) {
      if (stillDelay < 0) {  // the first of the still's images
        stillDelay = seconds(Clock::now() - lastInput);
        const auto& h = frame->header;
        stillRender = stage(h, "render") + stage(h, "readback") + stage(h, "network") + stage(h, "blend");
        stillEncode = stage(h, "encode");
        stillStream = stage(h, "stream");
        stillBusy = h["measured_s"].get<double>();
      }
      if (frame->header["codec"] == "png") break;
    }
  }
  // A wall's stills in turn: a camera message, then its still shown on every tile.
  double stillsPerSecond = 0;
  if (!tiles.empty()) {
    const int stills = 5;
    const auto first = Clock::now();
    for (int k = 0; k < stills; ++k) {
      ++seq;
      client.sendText(nlohmann::json{{"type", "camera"}, {"seq", seq}, {"camera", {{"azimuth", 2.0 * seq}}}}.dump());
      std::int64_t stillSeq = -1;
      while (stillSeq < 0) {
        auto frame = client.nextFrame(milliseconds(60000));
        if (!frame) break;
        if (frame->header["quality"] == "still" && frame->header["input_seq"] == seq && frame->header["codec"] == "png")
          stillSeq = frame->header["seq"];
      }
      const auto deadline = Clock::now() + std::chrono::seconds(60);
      auto shown = [&] {
        return std::all_of(tiles.begin(), tiles.end(), [&](const auto& t) { return t->lastSwap() >= stillSeq; });
      };
      while (!shown() && Clock::now() < deadline) std::this_thread::sleep_for(milliseconds(1));
    }
    stillsPerSecond = stills / seconds(Clock::now() - first);
  }
  const double encode = encodeSeconds(server);
  std::printf("delivered            %.1f frames/s (%d frames in %.1f s)\n", frames / elapsed, frames, elapsed);
  std::printf("latency              p50 %.1f ms, p95 %.1f ms (%zu frames reflecting new input)\n",
              1e3 * percentile(latency, 0.5), 1e3 * percentile(latency, 0.95), latency.size());
  std::printf("server overhead      p95 %.1f ms (latency less render and composite)\n",
              1e3 * percentile(overhead, 0.95));
  std::printf("  waiting for the frame in progress  p50 %.1f ms, p95 %.1f ms\n", 1e3 * percentile(waited, 0.5),
              1e3 * percentile(waited, 0.95));
  std::printf("  the rest (encode, transit)         p50 %.1f ms, p95 %.1f ms\n", 1e3 * percentile(ownOverhead, 0.5),
              1e3 * percentile(ownOverhead, 0.95));
  std::printf("    the copy to 8 bits and encode    p50 %.1f ms, p95 %.1f ms\n", 1e3 * percentile(encoding, 0.5),
              1e3 * percentile(encoding, 0.95));
  std::printf("    transit (both ways) and the rest p50 %.1f ms, p95 %.1f ms\n", 1e3 * percentile(transit, 0.5),
              1e3 * percentile(transit, 0.95));
  std::printf("bytes per frame      median %.1f KiB\n", percentile(bytes, 0.5) / 1024);
  std::printf("interactive frames   scale median %.3f (p5 %.3f), step median %.3g\n", percentile(scales, 0.5),
              percentile(scales, 0.05), percentile(steps, 0.5));
  std::printf("still after input    %.0f ms (its full render %.0f ms; %.0f ms besides)\n", 1e3 * stillDelay,
              1e3 * stillRender, 1e3 * (stillDelay - stillRender));
  std::printf("still's encode       %.0f ms, stream %.1f ms, of the render thread's %.0f ms (%.1f%%; every codec)\n",
              1e3 * stillEncode, 1e3 * stillStream, 1e3 * stillBusy,
              100 * (stillEncode + stillStream) / std::max(1e-9, stillBusy));
  std::printf("encode 1920x1080     %.1f ms (TurboJPEG, quality 50, 4:2:0, median of 15)\n", 1e3 * encode);
  if (!tiles.empty()) {
    std::printf("wall                 %zu tiles: %.1f frames/s shown on every tile while orbiting (%ld swaps)\n",
                tiles.size(), wallSwaps / elapsed, wallSwaps);
    std::printf("wall stills          %.2f stills/s (a camera message, then the PNG still on every tile, 5 in turn)\n",
                stillsPerSecond);
  }
  tiles.clear();
  server.stop(SIGTERM, milliseconds(5000));
  return 0;
}
