// vl3 serve under a client that orbits: a camera message every 16 ms, every frame acknowledged,
// for SECONDS; then the still after the last input, and TurboJPEG's encode of a 1920x1080 frame.
// Prints delivered frames per second, input-to-frame latency (p50, p95), the server's overhead
// (latency less render and composite, p95) split into the wait for the frame in progress, the
// copy to 8 bits and the encode, and the rest (transit), bytes per frame, and the still's delay.
// usage: vl3_bench_serve SECONDS [--mpi N] -- SERVE_ARGS...   (docs/streaming.md, Benchmarks)
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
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
    launcher = {"mpiexec", "--oversubscribe", "-n", argv[i + 1]};
    i += 2;
  }
  if (i < argc && std::string(argv[i]) == "--") ++i;
  for (; i < argc; ++i) args.push_back(argv[i]);

  ServeProcess server(args, launcher);
  WebSocketClient client(server.port(), "/ws?token=" + server.token());
  client.nextText("scene", milliseconds(60000));
  client.nextFrame(milliseconds(60000));  // the first still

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
    client.sendText(nlohmann::json{{"type", "ack"}, {"seq", header["seq"]}}.dump());
    ++frames;
    bytes.push_back(header["bytes"].get<double>());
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
  // The still: from the last input to the PNG that reflects it, less one full render.
  const auto lastInput = sent[seq];
  double stillDelay = -1, stillRender = 0;
  for (;;) {
    auto frame = client.nextFrame(milliseconds(30000));
    if (!frame) break;
    if (frame->header["quality"] == "still" && frame->header["input_seq"] == seq) {
      if (stillDelay < 0) {  // the first of the still's images
        stillDelay = seconds(Clock::now() - lastInput);
        const auto& h = frame->header;
        stillRender = stage(h, "render") + stage(h, "readback") + stage(h, "network") + stage(h, "blend");
      }
      if (frame->header["codec"] == "png") break;
    }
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
  std::printf("encode 1920x1080     %.1f ms (TurboJPEG, quality 50, 4:2:0, median of 15)\n", 1e3 * encode);
  server.stop(SIGTERM, milliseconds(5000));
  return 0;
}
