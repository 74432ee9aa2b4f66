// vl3 bench effects and vl3 bench accuracy: what each effect costs per backend, and what
// accuracy costs in time (error against a converged reference over a sweep of settings).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <ostream>
#include <sstream>

#include "model_commands.hpp"
#include "plot.hpp"
#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/pipeline/pipeline.hpp"
#include "vl3/registry.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3::app {
namespace {

// A scene's volume, transfer function and first camera, loaded once for every run.
struct LoadedScene {
  Volume volume;
  TransferFunction tf = TransferFunction::ramp(0.0, 1.0);
  Camera camera;
  ValueRange range;
};

LoadedScene loadScene(const Scene& scene) {
  LoadedScene loaded;
  loaded.volume = loadVolume(builtinRegistries(), scene.input, scene.load);
  if (scene.densify) loaded.volume = densify(loaded.volume);
  loaded.range = computeRange(loaded.volume);
  loaded.tf = sceneTransferFunction(scene, loaded.range);
  const double aspect = static_cast<double>(scene.width) / scene.height;
  loaded.camera = frameCamera(scene.camera, loaded.volume.geometry(), aspect, 0, 1);
  return loaded;
}

// One setting's renders: the last image, the median render-stage time of the frames after
// the first (which warms caches and builds kernels), and the median samples.
struct Timed {
  Image image;
  double seconds = 0.0, samples = 0.0;
  double gradientBytes = 0.0;  // what a precomputed gradient volume holds
};

struct RenderSetting {
  std::string backend;
  RenderParams params;
  int blocks = 1;
  PartialPrecision precision = PartialPrecision::Float32;
};

Timed timeRenders(const Scene& scene, const LoadedScene& loaded, const RenderSetting& setting, int frames) {
  static const Effects kNone;
  const Effects& effects = setting.params.effects ? *setting.params.effects : kNone;
  StageTimer setup;
  InProcessBlocks renderer(builtinRegistries(), setting.backend, loaded.volume, setting.blocks, setup, scene.device,
                           effects.ghostVoxels(setting.params.stepVoxels));
  renderer.setPartialPrecision(setting.precision);
  Timed timed;
  std::vector<double> seconds, samples;
  for (int frame = 0; frame < frames; ++frame) {
    StageTimer timer;
    timed.image = renderer.render(loaded.camera, setting.params, scene.width, scene.height, timer);
    if (frame == 0 && frames > 1) continue;
    seconds.push_back(timer.seconds(stage::render) + timer.seconds(stage::readback) + timer.seconds(stage::blend));
    samples.push_back(timer.counter("samples"));
    timed.gradientBytes = timer.counter("gradient_bytes");
  }
  timed.seconds = medianOf(seconds);
  timed.samples = medianOf(samples);
  return timed;
}

std::vector<std::string> backendsToRun(const std::vector<std::string>& asked) {
  return asked.empty() ? builtinRegistries().backends.availableNames() : asked;
}

// The single effects `bench effects` times, each against the plain scene; values a scene
// file did not give come from the data (an iso value at mid-range, a plane through the centre).
std::vector<std::pair<std::string, Effects>> singleEffects(const Scene& scene, const LoadedScene& loaded) {
  const Geometry& g = loaded.volume.geometry();
  const glm::dvec3 centre = g.origin + 0.5 * glm::dvec3(g.dims - Index3(1)) * g.spacing;
  std::vector<std::pair<std::string, Effects>> list;
  Effects shade;
  shade.shading = scene.effects.shading;
  shade.shading.enabled = true;
  list.emplace_back("shade", shade);  // the scene's gradient rule (auto unless it names one)
  for (const GradientMethod method :
       {GradientMethod::Central, GradientMethod::Precomputed, GradientMethod::Trilinear}) {
    if (method == shade.shading.gradient || (method == GradientMethod::Precomputed && loaded.volume.sparse())) continue;
    Effects rule = shade;
    rule.shading.gradient = method;
    list.emplace_back(std::string("shade (") + gradientMethodName(method) + ")", rule);
  }
  Effects mip;
  mip.mode = RayMode::MaximumIntensity;
  list.emplace_back("mip", mip);
  Effects iso;
  iso.mode = RayMode::Isosurface;
  iso.isoValue =
      scene.effects.mode == RayMode::Isosurface ? scene.effects.isoValue : 0.5 * (loaded.range.min + loaded.range.max);
  list.emplace_back("iso", iso);
  Effects isoShaded = iso;
  isoShaded.shading = shade.shading;
  list.emplace_back("iso+shade", isoShaded);
  Effects clip;
  clip.clipPlanes = scene.effects.clipPlanes;
  if (clip.clipPlanes.empty()) clip.clipPlanes.push_back({centre, {1.0, 0.0, 0.0}});
  list.emplace_back("clip", clip);
  Effects jitter;
  jitter.jitterSeed = scene.effects.jitterSeed.value_or(1u);
  list.emplace_back("jitter", jitter);
  Effects preint;
  preint.preIntegrated = true;
  list.emplace_back("preint", preint);
  if (scene.effects.any()) list.emplace_back("scene (" + scene.effects.variantName() + ")", scene.effects);
  return list;
}

}  // namespace

int benchEffects(const BenchQualityOptions& options, std::ostream& out, std::ostream& err) {
  const Scene& scene = options.scene;
  const LoadedScene loaded = loadScene(scene);
  const Effects none;
  const auto effects = singleEffects(scene, loaded);
  nlohmann::json rows = nlohmann::json::array();
  out << "vl3 bench effects: " << scene.input << ", " << scene.width << "x" << scene.height << ", step " << scene.step
      << ", " << options.frames << " frames per setting (the first warms up), " << options.repeats
      << " alternating rounds\n\n";
  out << "| backend | effect | frame s (median) | x plain | samples |\n|---|---|---|---|---|\n";
  for (const std::string& backend : backendsToRun(options.backends)) {
    // Rounds alternate plain and each effect, so drift in the machine's speed falls on all alike.
    std::vector<std::vector<double>> seconds(effects.size() + 1);
    std::vector<double> samples(effects.size() + 1, 0.0);
    for (int round = 0; round < options.repeats; ++round)
      for (std::size_t i = 0; i <= effects.size(); ++i) {
        RenderSetting setting{backend, renderParams(scene, loaded.tf)};
        setting.params.effects = i == 0 ? &none : &effects[i - 1].second;
        if (round == 0)
          err << "vl3: bench effects " << backend << " " << (i == 0 ? "plain" : effects[i - 1].first) << "\n";
        const Timed timed = timeRenders(scene, loaded, setting, options.frames);
        seconds[i].push_back(timed.seconds);
        samples[i] = timed.samples;
      }
    const double plain = medianOf(seconds[0]);
    for (std::size_t i = 0; i <= effects.size(); ++i) {
      const double s = medianOf(seconds[i]);
      const std::string name = i == 0 ? "plain" : effects[i - 1].first;
      out << "| " << backend << " | " << name << " | " << std::setprecision(4) << s << " | " << std::fixed
          << std::setprecision(2) << s / plain << std::defaultfloat << " | " << std::setprecision(6) << samples[i]
          << " |\n";
      rows.push_back({{"backend", backend},
                      {"effect", name},
                      {"seconds", s},
                      {"ratio", s / plain},
                      {"samples", samples[i]},
                      {"rounds", seconds[i]}});
    }
  }
  if (!options.json.empty()) writeTextAtomically(options.json, rows.dump(2) + "\n");
  return 0;
}

namespace {

// Error metrics of an image against the converged reference (premultiplied RGBA in [0, 1]).
struct ErrorMetrics {
  double rmse = 0.0, psnr = 0.0, maxAbs = 0.0, ssim = 1.0;
};

double luminance(const Rgba& p) { return 0.299 * p.r + 0.587 * p.g + 0.114 * p.b; }

// Mean SSIM of the luminance (over black) in 8 x 8 windows at a stride of 4, with the usual
// constants for a dynamic range of 1: C1 = 0.01^2, C2 = 0.03^2.
double meanSsim(const Image& a, const Image& b) {
  constexpr int kWindow = 8, kStride = 4;
  constexpr double c1 = 1e-4, c2 = 9e-4;
  double sum = 0.0;
  int windows = 0;
  for (int y0 = 0; y0 + kWindow <= a.height(); y0 += kStride)
    for (int x0 = 0; x0 + kWindow <= a.width(); x0 += kStride) {
      double ma = 0, mb = 0, va = 0, vb = 0, cov = 0;
      for (int y = y0; y < y0 + kWindow; ++y)
        for (int x = x0; x < x0 + kWindow; ++x) {
          ma += luminance(a.at(x, y));
          mb += luminance(b.at(x, y));
        }
      const double n = kWindow * kWindow;
      ma /= n;
      mb /= n;
      for (int y = y0; y < y0 + kWindow; ++y)
        for (int x = x0; x < x0 + kWindow; ++x) {
          const double da = luminance(a.at(x, y)) - ma, db = luminance(b.at(x, y)) - mb;
          va += da * da;
          vb += db * db;
          cov += da * db;
        }
      va /= n - 1;
      vb /= n - 1;
      cov /= n - 1;
      sum += (2 * ma * mb + c1) * (2 * cov + c2) / ((ma * ma + mb * mb + c1) * (va + vb + c2));
      ++windows;
    }
  return windows ? sum / windows : 1.0;
}

ErrorMetrics measureError(const Image& image, const Image& truth) {
  ErrorMetrics m;
  double squared = 0.0;
  for (std::size_t i = 0; i < image.pixelCount(); ++i)
    for (int c = 0; c < 4; ++c) {
      const double d = static_cast<double>(image.pixels()[i][c]) - static_cast<double>(truth.pixels()[i][c]);
      squared += d * d;
      m.maxAbs = std::max(m.maxAbs, std::abs(d));
    }
  m.rmse = std::sqrt(squared / (4.0 * static_cast<double>(image.pixelCount())));
  m.psnr = m.rmse > 0 ? 20.0 * std::log10(1.0 / m.rmse) : std::numeric_limits<double>::infinity();
  m.ssim = meanSsim(image, truth);
  return m;
}

struct SweepPoint {
  std::string backend, parameter, value;
  double seconds = 0.0;
  ErrorMetrics error;
  double extraBytes = 0.0;  // memory the setting adds (a precomputed gradient volume)
  bool pareto = false;
};

// The settings swept, one parameter at a time about the scene's own (step, early
// termination, exact interpolation, no pre-integration or jitter, float32 partials).
struct SweepSetting {
  std::string parameter, value;
  Effects effects;
  RenderSetting render;  // its backend and effects pointer are filled in per run
};

std::vector<SweepSetting> sweepSettings(const Scene& scene, const TransferFunction& tf, bool filtered, bool dense) {
  std::vector<SweepSetting> settings;
  auto base = [&](const std::string& parameter, const std::string& value) {
    SweepSetting s{parameter, value, scene.effects, {"", renderParams(scene, tf)}};
    return s;
  };
  for (double step : {0.125, 0.25, 0.5, 1.0, 2.0, 4.0}) {
    std::ostringstream name;
    name << step;
    SweepSetting s = base("step", name.str());
    s.render.params.stepVoxels = step;
    settings.push_back(s);
  }
  {
    SweepSetting s = base("interpolation", "nearest");
    s.render.params.interpolation = Interpolation::Nearest;
    settings.push_back(s);
  }
  if (filtered) {
    SweepSetting s = base("interpolation", "filtered");
    s.render.params.interpolation = Interpolation::Filtered;
    settings.push_back(s);
  }
  for (double threshold : {0.9, 0.95, 0.99, 0.999, 1.0}) {
    std::ostringstream name;
    name << threshold;
    SweepSetting s = base("early_termination", name.str());
    s.render.params.earlyTermination = threshold;
    settings.push_back(s);
  }
  for (double step : {1.0, 2.0, 4.0}) {
    std::ostringstream name;
    name << "on at step " << step;
    SweepSetting s = base("pre_integration", name.str());
    s.render.params.stepVoxels = step;
    s.effects.preIntegrated = true;
    settings.push_back(s);
  }
  for (double step : {1.0, 2.0}) {
    std::ostringstream name;
    name << "on at step " << step;
    SweepSetting s = base("jitter", name.str());
    s.render.params.stepVoxels = step;
    s.effects.jitterSeed = 1u;
    settings.push_back(s);
  }
  // A shaded scene: each gradient rule (a sparse volume keeps no precomputed one).
  if (scene.effects.shading.enabled)
    for (GradientMethod method : {GradientMethod::Central, GradientMethod::Precomputed, GradientMethod::Trilinear}) {
      if (method == GradientMethod::Precomputed && !dense) continue;
      SweepSetting s = base("gradient", gradientMethodName(method));
      s.effects.shading.gradient = method;
      settings.push_back(s);
    }
  for (PartialPrecision precision : {PartialPrecision::Float32, PartialPrecision::Half, PartialPrecision::Byte}) {
    SweepSetting s = base("partial_precision", std::string(partialPrecisionName(precision)) + " (4 blocks)");
    s.render.blocks = 4;
    s.render.precision = precision;
    settings.push_back(s);
  }
  return settings;
}

// Marks each backend's points that no faster point beats in RMSE.
void markPareto(std::vector<SweepPoint>& points) {
  for (SweepPoint& p : points) {
    p.pareto = true;
    for (const SweepPoint& q : points)
      if (&q != &p && q.backend == p.backend && q.seconds <= p.seconds && q.error.rmse <= p.error.rmse &&
          (q.seconds < p.seconds || q.error.rmse < p.error.rmse))
        p.pareto = false;
  }
}

std::string csvOf(const std::vector<SweepPoint>& points) {
  std::ostringstream csv;
  csv << "backend,parameter,value,seconds,rmse,psnr_db,max_abs,ssim,extra_bytes,pareto\n" << std::setprecision(6);
  for (const auto& p : points)
    csv << p.backend << "," << p.parameter << ",\"" << p.value << "\"," << p.seconds << "," << p.error.rmse << ","
        << p.error.psnr << "," << p.error.maxAbs << "," << p.error.ssim << "," << p.extraBytes << ","
        << (p.pareto ? 1 : 0) << "\n";
  return csv.str();
}

std::string markdownOf(const std::vector<SweepPoint>& points, const Scene& scene) {
  std::ostringstream md;
  md << "Scene " << scene.input << ", " << scene.width << "x" << scene.height
     << "; error against the reference backend at 1/16-voxel steps (double precision). * marks the Pareto front.\n\n"
     << "| backend | parameter | value | frame s | RMSE | PSNR dB | max abs | SSIM | extra MB |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& p : points)
    md << "| " << p.backend << " | " << p.parameter << " | " << p.value << (p.pareto ? " *" : "") << " | "
       << std::setprecision(3) << p.seconds << " | " << std::setprecision(3) << p.error.rmse << " | " << std::fixed
       << std::setprecision(1) << p.error.psnr << std::defaultfloat << " | " << std::setprecision(3) << p.error.maxAbs
       << " | " << std::setprecision(4) << p.error.ssim << " | " << std::setprecision(3) << p.extraBytes / 1e6
       << " |\n";
  return md.str();
}

void plotBackend(const std::vector<SweepPoint>& points, const std::string& backend, const std::string& png) {
  Plot plot;
  plot.title = "vl3 bench accuracy: " + backend;
  plot.xLabel = "time per frame (s)";
  plot.yLabel = "RMSE against the converged reference";
  PlotSeries all{"settings", "#4477aa", {}, {}, false, false, true};
  PlotSeries front{"Pareto front", "#cc3311", {}, {}, false, true, false};
  std::vector<const SweepPoint*> frontPoints;
  for (const auto& p : points) {
    if (p.backend != backend || !(p.error.rmse > 0)) continue;
    all.x.push_back(p.seconds);
    all.y.push_back(p.error.rmse);
    if (p.pareto) frontPoints.push_back(&p);
  }
  std::sort(frontPoints.begin(), frontPoints.end(), [](auto* a, auto* b) { return a->seconds < b->seconds; });
  for (const auto* p : frontPoints) {
    front.x.push_back(p->seconds);
    front.y.push_back(p->error.rmse);
  }
  plot.series = {all, front};
  writePlot(plot, png);
}

}  // namespace

int benchAccuracy(const BenchQualityOptions& options, std::ostream& out, std::ostream& err) {
  const Scene& scene = options.scene;
  const LoadedScene loaded = loadScene(scene);
  // A shaded scene's truth lights by central differences (the reference's `auto`): the shading
  // vl3 defines, against which the gradient sweep shows what the faster rules give up.
  err << "vl3: bench accuracy: converged reference (reference backend, 1/16-voxel steps)\n";
  RenderSetting converged{"reference", renderParams(scene, loaded.tf)};
  const Effects plainEffects = [&] {
    Effects e = scene.effects;
    e.jitterSeed.reset();
    e.preIntegrated = false;
    e.shading.gradient = GradientMethod::Central;
    return e;
  }();
  converged.params.effects = &plainEffects;
  converged.params.stepVoxels = 1.0 / 16.0;
  converged.params.earlyTermination = 1.0;
  const Image truth = timeRenders(scene, loaded, converged, 1).image;
  std::vector<SweepPoint> points;
  for (const std::string& backend : backendsToRun(options.backends)) {
    const bool filtered =
        builtinRegistries().backends.create(backend, "backend", scene.device)->capabilities().filteredInterpolation &&
        !loaded.volume.sparse();
    for (SweepSetting& s : sweepSettings(scene, loaded.tf, filtered, !loaded.volume.sparse())) {
      if (s.render.blocks > 1 && s.effects.mode == RayMode::MaximumIntensity) continue;  // MIP runs on one block
      err << "vl3: bench accuracy " << backend << " " << s.parameter << " " << s.value << "\n";
      s.render.backend = backend;
      s.render.params.effects = &s.effects;
      const Timed timed = timeRenders(scene, loaded, s.render, options.frames);
      points.push_back(
          {backend, s.parameter, s.value, timed.seconds, measureError(timed.image, truth), timed.gradientBytes});
    }
  }
  markPareto(points);
  std::filesystem::create_directories(options.out);
  writeTextAtomically(joinPath(options.out, "accuracy.csv"), csvOf(points));
  const std::string markdown = markdownOf(points, scene);
  writeTextAtomically(joinPath(options.out, "accuracy.md"), markdown);
  out << markdown;
  for (const std::string& backend : backendsToRun(options.backends)) {
    const std::string png = joinPath(options.out, "accuracy_" + backend + ".png");
    try {
      plotBackend(points, backend, png);
    } catch (const Error& e) {
      err << "vl3: bench accuracy: no plot for " << backend << ": " << e.what() << "\n";
    }
  }
  out << "\nwritten: " << joinPath(options.out, "accuracy.csv") << ", accuracy.md and accuracy_<backend>.png\n";
  return 0;
}

}  // namespace vl3::app
