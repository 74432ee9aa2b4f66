// vl3 model calibrate (renders at several sizes per backend, blends, an MPI ping-pong)
// and vl3 model ping-pong; the fits themselves are core's (model_calibration.hpp).
#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <map>
#include <optional>
#include <ostream>

#include "model_commands.hpp"
#include "vl3/blend_engine.hpp"
#include "vl3/error.hpp"
#include "vl3/model/model_calibration.hpp"
#include "vl3/pipeline/pipeline.hpp"
#include "vl3/registry.hpp"
#ifdef VL3_WITH_SERVE
#include "vl3/serve/frame_pieces.hpp"
#endif

namespace vl3::app {
namespace {

// A fresh folder of this process under the system's temporary directory.
std::string scratchFolder(const std::string& purpose) {
  const auto folder = std::filesystem::temp_directory_path() / ("vl3-" + purpose + "-" + std::to_string(getpid()));
  std::filesystem::create_directories(folder);
  return folder.string();
}

// The compiled compositors whose declared exchange is of `kind`, in declaration order: the
// calibration runs them to fit that kind's network terms.
std::vector<std::string> compiledCompositors(ExchangeShape::Kind kind) {
  std::vector<std::string> names;
  std::string whyNot;
  for (const auto& name : model::modelledCompositors({kind}))
    if (const auto* entry = builtinRegistries().compositors.find(name); entry && entry->available(whyNot))
      names.push_back(name);
  return names;
}

// The first of them; fails when the build has none.
std::string compiledCompositor(ExchangeShape::Kind kind) {
  const auto names = compiledCompositors(kind);
  if (names.empty()) fail("vl3 model calibrate", "no compiled compositor declares the exchange it needs to measure");
  return names.front();
}

// The flags of one calibration render: synthetic:field:`side` into a `size`^2 image for
// `frames` frames, early termination off (every sample of Samples_Ray is taken), on
// `threads` threads per rank (0: every core), through `compositor` (empty: none given).
std::string renderFlags(const std::string& backend, int side, int size, int frames, int threads,
                        const std::string& compositor) {
  return "--input synthetic:field:" + std::to_string(side) + " --backend " + backend + " --size " +
         std::to_string(size) + "x" + std::to_string(size) + " --frames " + std::to_string(frames) +
         " --early-termination 1" + (threads > 0 ? " --threads " + std::to_string(threads) : std::string()) +
         (compositor.empty() ? std::string() : " --compositor " + compositor);
}

// The backend the compositing runs render with: only their exchange and blend are measured, so
// the registry's first choice (the fastest available, tbb on a CPU) serves.
std::string compositingBackend() { return builtinRegistries().backends.resolve("auto", "backend").name; }

std::string machineName() {
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line, cpu;
  while (std::getline(cpuinfo, line))
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  return std::string(host) + " (" + std::to_string(model::nodeCores()) + " cores" + (cpu.empty() ? "" : ", " + cpu) +
         ")";
}

// Each size in a fresh `vl3 render` process, as users and the scaling runs start one: a
// fresh process faults in its block, which a reused one would not. Frame 0 gives the
// upload; the render is fitted from the steady frames only (frame 0's and 1's renders
// pay first-touch and warm-up costs, up to twice a steady frame's).
// `threads` > 0: each render on that many threads (--threads), else on all cores.
// `underMpi`: one rank under mpiexec, launched as the scaling runs are. Small frames differ
// by launch here: 32^3 into 96^2 renders in 0.85 ms as a rank and 1.2 ms started plainly
// (on two threads; on one the two agree), which the fit would take for a fixed cost.
std::vector<nlohmann::json> renderRecords(const std::string& backend, bool quick, bool underMpi, int threads = 0) {
  // 32^3 into large images is mostly per-pixel work, 192^3 into small ones mostly samples
  // and voxels: the corners that keep the frame-overhead columns apart.
  const std::vector<int> sides = quick ? std::vector<int>{32, 64, 128} : std::vector<int>{32, 64, 128, 192};
  const std::vector<int> images = quick ? std::vector<int>{96, 256} : std::vector<int>{128, 256, 512};
  const std::string folder = scratchFolder("calibrate");
  std::vector<nlohmann::json> records;
  for (int side : sides)
    for (int image : images) {
      const std::string arguments =
          renderFlags(backend, side, image, static_cast<int>(kWarmUpFrames) + (quick ? 3 : 5), threads, "");
      std::vector<nlohmann::json> frames;
      try {
        frames = underMpi
                     ? renderRecordsOf(
                           mpiexecSelf(1),
                           arguments + " --compositor " + compiledCompositor(ExchangeShape::Kind::DirectSend), folder)
                     : renderRecordsOf(selfCommand(), arguments, folder);
      } catch (...) {
        std::filesystem::remove_all(folder);
        throw;
      }
      for (std::size_t frame = 0; frame < frames.size(); ++frame) {
        // One rank's compositing stages are copies of its own image: not what the fits of
        // the network and blend terms are for.
        for (const char* name : {"network", "composite-upload", "blend", "composite-readback"})
          frames[frame]["stages"].erase(name);
        if (frame == 0)
          frames[frame]["stages"].erase("render");  // its render pays the first touches
        else if (frame < kWarmUpFrames)
          continue;
        // The pixels whose rays hit the volume, for the per-pixel term (the camera orbits).
        const auto one =
            runProblem(side, image, image, 1, threads, static_cast<int>(frame), static_cast<int>(frames.size()), true);
        frames[frame]["footprint_pixels"] = one.footprints.front();
        records.push_back(std::move(frames[frame]));
      }
    }
  std::filesystem::remove_all(folder);
  return records;
}

// The CPU blend engine's seconds per blended pixel (T_BlendImages) and per pixel of the
// first layer, which it copies (T_BlendCopy), on one lane; the model divides pixels by
// Frag_GPU, so the calibration multiplies both by it.
model::LinearFit fitBlend(bool quick) {
  CpuBlendEngine engine;
  std::vector<std::vector<double>> x;
  std::vector<double> y;
  // A compositor's first layer is its own image, rendered before the exchange and out of
  // cache by now; the others have just arrived, and the output is new.
  std::vector<unsigned char> evict(std::size_t{64} << 20);
  // Compositors blend strips of partial images: from a few thousand pixels (many ranks,
  // small images) to whole frames, one layer (a lone rank's copy) to eight.
  for (const int pixels : {1 << 12, 1 << 14, 1 << 16, 1 << 18}) {
    for (const int layers : {1, 2, 4, 8}) {
      std::vector<std::vector<Rgba>> pieces(static_cast<std::size_t>(layers),
                                            std::vector<Rgba>(static_cast<std::size_t>(pixels), Rgba(0.1f)));
      std::vector<PixelSpan> spans;
      for (const auto& piece : pieces) spans.push_back({piece.data(), piece.size()});
      std::vector<double> seconds;
      for (int rep = 0; rep < (quick ? 3 : 7); ++rep) {
        std::fill(evict.begin(), evict.end(), static_cast<unsigned char>(rep));
        for (std::size_t layer = 1; layer < pieces.size(); ++layer)  // received: in cache
          std::fill(pieces[layer].begin(), pieces[layer].end(), Rgba(0.1f));
        std::vector<Rgba> out(static_cast<std::size_t>(pixels));
        StageTimer timer;
        engine.blendInOrder(spans, 1024, out.data(), timer);
        seconds.push_back(timer.seconds(stage::blend));
      }
      x.push_back({static_cast<double>(layers - 1) * pixels, static_cast<double>(pixels)});
      y.push_back(medianOf(seconds));
    }
  }
  return model::fitLeastSquares(x, y);
}

// Seconds per byte of `copy` over 1-16 MiB: the median of its repetitions per size, fitted
// through the origin. `copy(bytes, source)` returns the seconds it timed.
using TimedCopy = std::function<double(std::size_t, const std::vector<std::byte>&)>;
model::LinearFit fitCopySeconds(bool quick, const TimedCopy& copy) {
  std::vector<std::vector<double>> x;
  std::vector<double> y;
  for (const std::size_t bytes : {std::size_t{1} << 20, std::size_t{1} << 22, std::size_t{1} << 24}) {
    const std::vector<std::byte> source(bytes, std::byte{1});
    std::vector<double> seconds;
    for (int rep = 0; rep < (quick ? 4 : 8); ++rep) seconds.push_back(copy(bytes, source));
    x.push_back({static_cast<double>(bytes)});
    y.push_back(medianOf(seconds));
  }
  return model::fitLeastSquares(x, y);
}

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// BW_LocalCopy: the root's copy of its own strip into the frame. The frame was zeroed (its
// pages are in) when the frame began, and the render and blend since have pushed it and the
// strip out of the core's cache: a copy between two mapped buffers, after 8 MiB of other
// writes.
model::LinearFit fitLocalCopy(bool quick) {
  std::vector<std::byte> other(std::size_t{8} << 20);
  return fitCopySeconds(quick, [&](std::size_t bytes, const std::vector<std::byte>& strip) {
    std::vector<std::byte> frame(bytes);
    std::memset(other.data(), 1, other.size());
    const auto start = std::chrono::steady_clock::now();
    std::memcpy(frame.data(), strip.data(), bytes);
    return secondsSince(start);
  });
}

// BW_Pack: what a compositor does to each message besides sending it: a new message
// filled from the rows, then on receipt a new zeroed region filled from the message;
// then the freed memory is reused, as MpiSession arranges for MPI runs.
model::LinearFit fitPacking(bool quick) {
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  return fitCopySeconds(quick, [](std::size_t bytes, const std::vector<std::byte>& source) {
    const auto start = std::chrono::steady_clock::now();
    std::vector<std::byte> message(source.begin(), source.end());
    std::vector<std::byte> region(bytes);
    std::memcpy(region.data(), message.data(), bytes);
    return secondsSince(start);
  });
}

// Launches `mpiexec -n 2 vl3 model ping-pong`; false (with a note) when it cannot run.
bool measureNetwork(model::Calibration& c, bool quick, nlohmann::json& notes) {
  const std::string curveFile =
      (std::filesystem::temp_directory_path() / ("vl3-pingpong-" + std::to_string(getpid()) + ".json")).string();
  const std::string command =
      mpiexecSelf(2) + " model ping-pong --json '" + curveFile + "'" + (quick ? " --quick" : "") + " >/dev/null 2>&1";
  if (std::system(command.c_str()) != 0) {
    notes.push_back("network not measured: '" + command + "' failed (is Open MPI installed?)");
    return false;
  }
  std::ifstream in(curveFile);
  const auto curve = nlohmann::json::parse(in);
  std::filesystem::remove(curveFile);
  c.parameters.network.bytes = curve.at("bytes").get<std::vector<double>>();
  c.parameters.network.seconds = curve.at("seconds").get<std::vector<double>>();
  std::vector<std::vector<double>> x;
  for (double b : c.parameters.network.bytes) x.push_back({1.0, b});
  const auto fit = model::fitLeastSquares(x, c.parameters.network.seconds);
  c.parameters.s = std::max(0.0, fit.coefficients[0]);
  c.parameters.BW_Node = fit.coefficients[1] > 0 ? 1.0 / fit.coefficients[1] : 0.0;
  c.fits["s,BW_Node"] = model::fitJson(fit, "ping-pong between 2 ranks on this machine");
  return true;
}

model::Calibration freshCalibration(const std::string& backend) {
  model::Calibration c;
  c.machine = machineName();
  c.backend = backend;
  c.parameters.name = c.machine + ", " + backend;
  c.parameters.d_pixel = sizeof(Rgba);  // partial images travel as float RGBA
  c.parameters.d_voxel = 1;
  c.parameters.cores = model::nodeCores();
  c.parameters.compositeOnHost = true;  // compositors blend with the cpu engine by default
  return c;
}

// The copies a lone rank makes, as compositing makes them: one-rank parallel direct-send
// renders under mpiexec (frames 2-7 of 8) at sizes from a weak-scaling strip to a whole
// frame. Their network stage is the root's copy of its own image into the frame, their
// blend stage the blend engine's copy of that image as a first layer. The copy alone in
// this process runs twice as fast as in a rank that has just rendered (here 34-42 GB/s
// against 17-21), and per byte it costs more once the image outgrows the core's cache.
struct OneRankCopies {
  model::LinearFit localCopy;                       // bytes through the origin: 1 / BW_LocalCopy
  model::MeasuredCurve localCopyCurve, firstLayer;  // copy-curve: medians per size, from 0 bytes
};

// Medians of `seconds` per size as a curve that starts at 0 bytes in 0 s.
model::MeasuredCurve curveOfMedians(const std::map<double, std::vector<double>>& secondsBySize) {
  model::MeasuredCurve curve{{0.0}, {0.0}};
  for (const auto& [bytes, seconds] : secondsBySize) {
    curve.bytes.push_back(bytes);
    curve.seconds.push_back(medianOf(seconds));
  }
  return curve;
}

// Empty when mpiexec cannot run (a note says so; the copy alone stands in).
std::optional<OneRankCopies> measureOneRankCopies(bool quick, double pixelBytes, nlohmann::json& notes) {
  const std::string folder = scratchFolder("local-copy");
  std::map<double, std::vector<double>> local, firstLayer;  // seconds by bytes
  try {
    for (const int side : quick ? std::vector<int>{128, 320} : std::vector<int>{128, 160, 256, 362, 512}) {
      // As the calibration's other compositing runs: early termination off, every core. The
      // volume (8 MiB) is past the cores' L2, as a real block is: after a 64^3 (1 MiB) render
      // a 400 KB image was still partly cached, and its copy measured a quarter faster.
      const std::string arguments = renderFlags(compositingBackend(), 128, side, 8, model::nodeCores(),
                                                compiledCompositor(ExchangeShape::Kind::DirectSend));
      const auto frames = renderRecordsOf(mpiexecSelf(1), arguments, folder);
      const double bytes = static_cast<double>(side) * side * pixelBytes;
      for (std::size_t frame = kWarmUpFrames; frame < frames.size(); ++frame) {
        const auto& stages = frames[frame]["stages"];
        if (const double seconds = stages.value("network", 0.0); seconds > 0) local[bytes].push_back(seconds);
        if (const double seconds = stages.value("blend", 0.0); seconds > 0) firstLayer[bytes].push_back(seconds);
      }
    }
  } catch (const Error& e) {
    notes.push_back(std::string("BW_LocalCopy from the copy alone: one-rank runs failed: ") + e.what());
    local.clear();
  }
  std::filesystem::remove_all(folder);
  if (local.empty()) return std::nullopt;
  std::vector<std::vector<double>> x;
  std::vector<double> y;
  for (const auto& [bytes, times] : local)
    for (const double seconds : times) {
      x.push_back({bytes});
      y.push_back(seconds);
    }
  OneRankCopies copies{model::fitLeastSquares(x, y), curveOfMedians(local), {}};
  if (!firstLayer.empty()) copies.firstLayer = curveOfMedians(firstLayer);
  return copies;
}

// One record for a run: its first steady frame with each stage replaced by the stage's
// median over the steady frames. A run's network stage is skewed: now and then a frame
// finishes its exchange in a third of the usual time (its ranks happened to be scheduled
// together), and a fit weighted by 1/y^2 over single frames leaned toward those lucky
// frames, while the scaling runs are judged by their median frames.
nlohmann::json medianRecord(const std::vector<nlohmann::json>& steady) {
  nlohmann::json median = steady.front();
  for (auto& [name, seconds] : median["stages"].items()) {
    std::vector<double> values;
    for (const auto& frame : steady) values.push_back(frame["stages"].value(name, 0.0));
    seconds = medianOf(values);
  }
  return median;
}

// exchange (parallel direct-send) and serial-gather (serial direct-send): compositing as
// it runs, at 2, 4 and 8 ranks (at most 4 per core), renders of growing images under
// mpiexec; per rank count, the network stage of the steady frames against the messages
// and bytes of the root's critical path (as the model counts them) gives s and BW_Node.
// `label`: the compositor the fits are kept for (empty: parallel direct-send's, shared).
// A compositor's own fits start at 4 ranks: at 2, binary swap and radix-k send what
// parallel direct-send sends (half an image each way, then half to the root), and their
// own 2-rank fits differed from the shared one by noise alone (up to 40%).
std::vector<model::RankNetwork> measureExchanges(const std::string& compositor, const std::string& label, bool quick,
                                                 const model::Calibration& start, nlohmann::json& notes,
                                                 bool inPlace = false) {
  const int cores = model::nodeCores();
  const std::string folder = scratchFolder("exchange");
  std::vector<model::RankNetwork> fitted;
  for (int ranks = label.empty() || inPlace ? 2 : 4; ranks <= std::min(8, 4 * cores); ranks *= 2) {
    std::vector<nlohmann::json> records;
    for (const int side : quick ? std::vector<int>{128, 320} : std::vector<int>{128, 256, 512}) {
      // The link itself with messages; in place (the default on one node) only the wait.
      const std::string arguments =
          renderFlags(compositingBackend(), 64, side, 10, std::max(1, cores / ranks), compositor) +
          (inPlace ? "" : " --shared-memory off");
      std::vector<nlohmann::json> frames;
      try {
        frames = renderRecordsOf(mpiexecSelf(ranks), arguments, folder);
      } catch (const Error& e) {
        notes.push_back(compositor + " not measured at " + std::to_string(ranks) + " ranks: " + e.what());
        break;
      }
      if (frames.size() > kWarmUpFrames)
        records.push_back(medianRecord({frames.begin() + kWarmUpFrames, frames.end()}));
    }
    const double blendFactor = model::blendFactorOf(records, start.parameters);
    if (inPlace) {  // nothing sent: the network stage is rank 0's wait, the median over sizes
      std::vector<double> waits;
      for (const auto& r : records) waits.push_back(r["stages"].value("network", 0.0));
      if (!waits.empty()) fitted.push_back({ranks, medianOf(waits), 0.0, label, blendFactor});
      continue;
    }
    const auto c = model::fitFromRecords(records, 1, start);
    if (c.fits.contains("s,BW_Node"))
      fitted.push_back({ranks, c.parameters.s, c.parameters.BW_Node, label, blendFactor});
  }
  std::filesystem::remove_all(folder);
  return fitted;
}

// Whether the backend runs on as many threads as --threads gives it (the lane-count and
// oversubscription fits need that).
bool takesThreadCount(const std::string& backend) {
  return builtinRegistries().backends.create(backend, "backend")->capabilities().threadCount;
}

// lane-count: the render fit again with one thread, the share of a rank that has fewer
// threads than the node has cores (as the scaling runs give each rank).
void measureOneLane(model::Calibration& c, const std::string& backend, bool quick, bool underMpi) {
  if (!takesThreadCount(backend) || c.parameters.Frag_GPU <= 1) return;
  const auto one = model::fitFromRecords(renderRecords(backend, quick, underMpi, 1), 1, freshCalibration(backend));
  const auto& p = one.parameters;
  if (p.T_ProcessSampleMarginal <= 0) {
    c.notes.push_back("lane-count: the one-thread render fit failed; the all-core fit serves every thread count");
    return;
  }
  c.parameters.renderByLanes = {model::frameOverheadFit(p, 1)};
  for (const auto& [term, fit] : one.fits.items())
    if (term.rfind("T_RenderFixed", 0) == 0) c.fits["lane-count: " + term + " (one thread)"] = fit;
}

// oversubscribed: one-thread ranks under mpiexec at 2 and 4 per core (a scene unlike the
// validation's); the render stage of the slowest rank over the model's prediction with
// fair sharing gives the slowdown at that load.
void measureOversubscription(model::Calibration& c, const std::string& backend, bool quick) {
  const int cores = c.parameters.cores;
  if (!takesThreadCount(backend) || cores <= 0) return;
  const std::string folder = scratchFolder("oversubscribed");
  model::Refinements fairSharing = model::Refinements::all();
  fairSharing.activePixels = fairSharing.oversubscribed = false;
  constexpr int kSide = 128, kImage = 384;
  const int frames = static_cast<int>(kWarmUpFrames) + (quick ? 3 : 5);
  std::vector<model::SharingSlowdown> points;
  // One launch's render varies with where the scheduler puts its ranks (its factor
  // ranged x 0.84-1.24 between calibrations), so the factor is the median of launches.
  const int launches = quick ? 1 : 3;
  const std::string compositor = compiledCompositor(ExchangeShape::Kind::DirectSend);
  for (const int load : {2, 4}) {
    const int ranks = load * cores;
    if (ranks > 64) break;
    std::vector<double> predicted;
    for (int frame = static_cast<int>(kWarmUpFrames); frame < frames; ++frame) {
      const auto p = runProblem(kSide, kImage, kImage, ranks, 1, frame, frames, true);
      predicted.push_back(model::predict(c.parameters, p, compositor, fairSharing).render);
    }
    if (!(medianOf(predicted) > 0)) continue;
    std::vector<double> factors;
    try {
      for (int launch = 0; launch < launches; ++launch) {
        const auto records =
            renderRecordsOf(mpiexecSelf(ranks), renderFlags(backend, kSide, kImage, frames, 1, compositor), folder);
        std::vector<double> measured;
        for (std::size_t frame = kWarmUpFrames; frame < records.size(); ++frame)
          measured.push_back(records[frame]["stages"].value("render", 0.0));
        factors.push_back(medianOf(measured) / medianOf(predicted));
      }
    } catch (const Error& e) {
      c.notes.push_back("oversubscribed: not measured at " + std::to_string(ranks) + " ranks: " + e.what());
      break;
    }
    points.push_back({double(load), medianOf(factors)});
  }
  std::filesystem::remove_all(folder);
  c.parameters.oversubscribed = points;
}

void printCalibration(const model::Calibration& c, const std::string& path, std::ostream& out) {
  const auto& m = c.parameters;
  out << c.backend << " -> " << path << "\n"
      << std::scientific << std::setprecision(3) << "  BW_SystemBus    " << m.BW_SystemBus << " B/s (upload)\n"
      << "  upload-fixed    " << m.T_UploadFixed << " s + bytes / " << m.BW_UploadMarginal << " B/s\n"
      << "  BW_Readback     " << m.BW_Readback << " B/s\n"
      << "  Frag_GPU        " << m.Frag_GPU << " lanes\n"
      << "  T_ProcessSample " << m.T_ProcessSample << " s per sample per lane\n"
      << "  T_BlendImages   " << m.T_BlendImages << " s per pixel per lane\n"
      << "  T_BlendCopy     " << m.T_BlendCopy << " s per pixel per lane (a first layer)\n"
      << "  s               " << m.s << " s\n"
      << "  BW_Node         " << m.BW_Node << " B/s\n"
      << "  BW_Pack         " << m.BW_Pack << " B/s\n"
      << "  BW_LocalCopy    " << m.BW_LocalCopy << " B/s\n"
      << std::defaultfloat << std::setprecision(6);
  for (const auto& [label, curve] : {std::pair{"copy-curve: local copy", &m.localCopyCurve},
                                     std::pair{"copy-curve: first layer", &m.firstLayerCurve}})
    for (std::size_t i = 1; i < curve->bytes.size(); ++i)
      out << "  " << label << " of " << curve->bytes[i] << " B: " << curve->seconds[i] << " s\n";
  out << "  frame-overhead  " << m.T_RenderFixed << " s + " << m.T_ProcessSampleMarginal << " s per sample + "
      << m.T_PixelMarginal << " s per pixel + " << m.T_VoxelMarginal << " s per voxel, per lane\n";
  for (const auto& f : m.renderByLanes)
    out << "  render on " << f.lanes << " lane(s): " << f.T_RenderFixed << " s + " << f.T_ProcessSampleMarginal
        << " s per sample + " << f.T_PixelMarginal << " s per pixel + " << f.T_VoxelMarginal
        << " s per voxel, per lane\n";
  for (const auto& point : m.oversubscribed)
    out << "  oversubscribed x" << point.load << " threads per core: render x " << point.factor << "\n";
  for (const auto& e : m.exchanges)
    out << "  exchange" << (e.compositor.empty() ? "" : " (" + e.compositor + ")") << " at " << e.ranks << " ranks: s "
        << e.s << " s, BW_Node " << e.BW_Node << " B/s, blend x " << e.blendFactor << "\n";
  for (const auto& e : m.gathers)
    out << "  serial gather at " << e.ranks << " ranks: s " << e.s << " s, BW_Node " << e.BW_Node << " B/s, blend x "
        << e.blendFactor << "\n";
  for (const auto& [term, fit] : c.fits.items())
    out << "  fit " << term << ": " << fit["points"] << " points, rms " << fit["rms_s"].get<double>()
        << " s, median relative residual " << fit["median_relative"].get<double>() << "\n";
  for (const auto& note : c.notes) out << "  note: " << note.get<std::string>() << "\n";
}

}  // namespace

// T_EncodePixel and d_encoded of each codec vl3 streams in: a rendered frame (one spacing a
// sample, the default transfer function) converted and encoded as the frame loop does it, the
// median of several runs on one core. JPEG only where the server is built (TurboJPEG).
void measureCodecs(model::Calibration& c, bool quick) {
  Scene scene;
  scene.input = "synthetic:marschner-lobb:96";
  scene.backend = builtinRegistries().backends.resolve("auto", "backend").name;
  scene.width = quick ? 640 : 1280;
  scene.height = quick ? 360 : 720;
  const auto driver = makeLocalDriver(builtinRegistries(), scene);
  const TransferFunction tf = sceneTransferFunction(scene, driver->range());
  const FrameRequest request{frameCamera(scene.camera, driver->global(), 16.0 / 9.0, 0, 1),
                             scene.width,
                             scene.height,
                             renderParams(scene, tf),
                             {}};
  Frame frame;
  driver->render(request, frame);
  const ImageShare share{scene.width, scene.height, 0, scene.height, frame.image.pixels()};
  const double pixels = static_cast<double>(scene.width) * scene.height;
  std::vector<std::pair<std::string, ShareEncoder>> encoders{{"png", pngRowsEncoder(glm::vec3(0.0f), 1)}};
#ifdef VL3_WITH_SERVE
  for (const auto& [name, quality, chroma] : {std::tuple{"jpeg-q50", 50, serve::ChromaSubsampling::Quarter},
                                              {"jpeg-q90", 90, serve::ChromaSubsampling::Full}}) {
    serve::PieceRequest jpeg;
    jpeg.codecs = {kCodecJpeg};
    jpeg.jpegQuality = quality;
    jpeg.chroma = chroma;
    jpeg.regions = {{0, 0, scene.width, scene.height}};
    encoders.emplace_back(name, serve::pieceEncoder(jpeg, glm::vec3(0.0f), 1));
  }
#endif
  // The fit's quality as the other terms report it: each run's distance from its codec's median.
  std::vector<double> squared, relative;
  std::string measured;
  for (const auto& [name, encode] : encoders) {
    std::vector<double> times;
    double bytes = 0;
    for (int run = 0; run < (quick ? 3 : 7); ++run) {
      const auto start = std::chrono::steady_clock::now();
      const auto pieces = encode(share);
      times.push_back(secondsSince(start));
      bytes = 0;
      for (const auto& piece : pieces) bytes += static_cast<double>(piece.bytes.size());
    }
    const double median = medianOf(times);
    for (double t : times) {
      squared.push_back((t - median) * (t - median));
      relative.push_back(std::abs(t - median) / median);
    }
    c.parameters.codecs.push_back({name, median / pixels, bytes / pixels});
    if (!measured.empty()) measured += ", ";  // apart: GCC 12 warns wrongly of overlap in "" + string
    measured += name;
  }
  model::LinearFit fit;
  fit.points = squared.size();
  double sum = 0;
  for (double v : squared) sum += v;
  fit.rmsResidual = std::sqrt(sum / static_cast<double>(squared.size()));
  fit.medianRelativeResidual = medianOf(relative);
  c.fits["codecs"] = model::fitJson(fit, measured + " of a " + std::to_string(scene.width) + "x" +
                                             std::to_string(scene.height) + " frame of " + scene.input + " by " +
                                             scene.backend + ", on one core (each codec's median of its runs)");
}

int modelCalibrate(const CalibrateOptions& options, std::ostream& out, std::ostream& err) {
  std::filesystem::create_directories(options.out);
  const double cores = model::nodeCores();
  if (!options.records.empty()) {
    if (options.fitBackend.empty()) fail("--records-backend", "name the backend the records were measured with");
    std::vector<nlohmann::json> records;
    for (const auto& file : options.records)
      for (auto& r : readRecords(file)) records.push_back(std::move(r));
    auto c =
        model::fitFromRecords(records, options.lanes > 0 ? options.lanes : cores, freshCalibration(options.fitBackend));
    c.notes.push_back("fitted from " + std::to_string(records.size()) + " records");
    const std::string path = options.out + "/" + options.fitBackend + ".json";
    model::writeCalibration(c, path);
    printCalibration(c, path, out);
    return 0;
  }
  const auto backends = options.backends.empty() ? builtinRegistries().backends.availableNames() : options.backends;
  model::Calibration network = freshCalibration("");
  nlohmann::json networkNotes = nlohmann::json::array();
  const bool haveNetwork = options.network && measureNetwork(network, options.quick, networkNotes);
  const auto blend = fitBlend(options.quick);
  const auto packing = fitPacking(options.quick);
  model::Calibration codecs = freshCalibration("");
  measureCodecs(codecs, options.quick);
  const auto localCopy = fitLocalCopy(options.quick);
  nlohmann::json exchangeNotes = nlohmann::json::array();
  model::Calibration exchangeStart = freshCalibration(compositingBackend());
  exchangeStart.parameters.BW_Pack = 1.0 / packing.coefficients[0];
  exchangeStart.parameters.BW_LocalCopy = 1.0 / localCopy.coefficients[0];
  std::string localCopyFrom = "a strip into a frame zeroed before, out of cache: 1-16 MiB";
  auto localCopyFit = localCopy;
  if (options.network)
    if (const auto measured = measureOneRankCopies(options.quick, exchangeStart.parameters.d_pixel, exchangeNotes);
        measured && measured->localCopy.coefficients[0] > 0) {
      localCopyFit = measured->localCopy;
      exchangeStart.parameters.BW_LocalCopy = 1.0 / measured->localCopy.coefficients[0];
      exchangeStart.parameters.localCopyCurve = measured->localCopyCurve;
      exchangeStart.parameters.firstLayerCurve = measured->firstLayer;
      localCopyFrom =
          "the network stage of one-rank parallel direct-send runs of synthetic:field:128, 128^2-512^2 (the root's "
          "own image)";
    }
  exchangeStart.parameters.Frag_GPU = 1;  // the blend engine runs on one lane
  exchangeStart.parameters.T_BlendImages = blend.coefficients[0];
  exchangeStart.parameters.T_BlendCopy = blend.coefficients[1];
  std::vector<model::RankNetwork> exchanges, gathers;
  if (options.network) {
    exchanges = measureExchanges(compiledCompositor(ExchangeShape::Kind::DirectSend), "", options.quick, exchangeStart,
                                 exchangeNotes);
    gathers = measureExchanges(compiledCompositor(ExchangeShape::Kind::Gather), "", options.quick, exchangeStart,
                               exchangeNotes);
    for (auto& wait : measureExchanges(compiledCompositor(ExchangeShape::Kind::DirectSend), model::kInPlaceWait,
                                       options.quick, exchangeStart, exchangeNotes, true))
      exchanges.push_back(std::move(wait));
    // Swap rounds send fewer, larger messages per round; --quick leaves them the shared fits
    // to stay under its time.
    if (!options.quick)
      for (const std::string& own : compiledCompositors(ExchangeShape::Kind::SwapRounds))
        for (auto& fit : measureExchanges(own, own, false, exchangeStart, exchangeNotes))
          exchanges.push_back(std::move(fit));
  }
  for (const auto& backend : backends) {
    err << "vl3: calibrating " << backend << "\n";
    // A backend serial by design (the reference) renders on one lane.
    const double lanes = builtinRegistries().backends.create(backend, "backend")->capabilities().serial ? 1.0 : cores;
    auto c =
        model::fitFromRecords(renderRecords(backend, options.quick, haveNetwork), lanes, freshCalibration(backend));
    c.parameters.T_BlendImages = blend.coefficients[0] * lanes;
    c.parameters.T_BlendCopy = blend.coefficients[1] * lanes;
    c.fits["T_BlendImages,T_BlendCopy"] = model::fitJson(
        blend, "the cpu blend engine, 1-8 layers of 2^12-2^18 pixels, the first out of cache, per pixel on one lane");
    c.parameters.BW_Pack = exchangeStart.parameters.BW_Pack;
    c.fits["BW_Pack"] = model::fitJson(packing, "a new message from the rows, a new zeroed region from it: 1-16 MiB");
    c.parameters.BW_LocalCopy = exchangeStart.parameters.BW_LocalCopy;
    c.parameters.localCopyCurve = exchangeStart.parameters.localCopyCurve;
    c.parameters.firstLayerCurve = exchangeStart.parameters.firstLayerCurve;
    c.fits["BW_LocalCopy"] = model::fitJson(localCopyFit, localCopyFrom);
    if (c.parameters.BW_SystemBus <= 0) c.notes.push_back("upload not measured: the backend reported no upload time");
    c.notes.push_back(haveNetwork ? "render fitted from one-rank runs under mpiexec, launched as the scaling runs are"
                                  : "render fitted from plain processes: mpiexec was not used");
    if (haveNetwork) {
      c.parameters.s = network.parameters.s;
      c.parameters.BW_Node = network.parameters.BW_Node;
      c.parameters.network = network.parameters.network;
      c.fits["s,BW_Node"] = network.fits["s,BW_Node"];
    }
    for (const auto& note : networkNotes) c.notes.push_back(note);
    for (const auto& note : exchangeNotes) c.notes.push_back(note);
    c.parameters.exchanges = exchanges;
    c.parameters.gathers = gathers;
    measureOneLane(c, backend, options.quick, haveNetwork);
    if (options.network) measureOversubscription(c, backend, options.quick);
    c.parameters.codecs = codecs.parameters.codecs;
    c.fits["codecs"] = codecs.fits["codecs"];
    const std::string path = options.out + "/" + backend + ".json";
    model::writeCalibration(c, path);
    printCalibration(c, path, out);
  }
  return 0;
}

int modelPingPong(Communicator& comm, const std::string& jsonOut, bool quick, std::ostream& out) {
  constexpr int kTag = 7;
  std::vector<double> sizes, oneWay;
  for (double bytes = 8; bytes <= (quick ? 4 << 20 : 32 << 20); bytes *= 4) sizes.push_back(bytes);
  for (double bytes : sizes) {
    const int reps = bytes < 65536 ? (quick ? 50 : 200) : (quick ? 5 : 20);
    std::vector<double> seconds;
    for (int rep = 0; rep < reps; ++rep) {
      comm.barrier();
      if (comm.rank() > 1) continue;
      const auto start = std::chrono::steady_clock::now();
      if (comm.rank() == 0) {
        comm.send(1, kTag, Message(static_cast<std::size_t>(bytes)));
        comm.flush();
        (void)comm.receive(1, kTag);
      } else {
        auto message = comm.receive(0, kTag);
        comm.send(0, kTag, std::move(message));
        comm.flush();
      }
      seconds.push_back(secondsSince(start) / 2);
    }
    if (comm.rank() == 0) oneWay.push_back(medianOf(seconds));
  }
  comm.barrier();
  if (comm.rank() != 0) return 0;
  const nlohmann::json curve = {{"bytes", sizes}, {"seconds", oneWay}};
  std::ofstream file(jsonOut);
  file << curve.dump() << "\n";
  if (!file) fail(jsonOut, "cannot write the ping-pong curve");
  for (std::size_t i = 0; i < sizes.size(); ++i)
    out << std::setw(12) << sizes[i] << " bytes  " << oneWay[i] * 1e6 << " us one way\n";
  return 0;
}

}  // namespace vl3::app
