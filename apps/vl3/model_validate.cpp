// vl3 model validate: the strong and weak scaling runs under mpiexec, predicted from the
// calibration, and the paper's Table 1 (RMS error per stage group) for this machine.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "model_commands.hpp"
#include "plot.hpp"
#include "vl3/error.hpp"
#include "vl3/model/model_calibration.hpp"

namespace vl3::app {
namespace {

// The four curves of the paper's figures, in this order.
using Groups = std::array<double, 4>;
constexpr const char* kGroupNames[] = {"Vol.Rend.", "Comp.Net.", "Comp.Rend.", "Total"};

Groups groupsOf(const model::Prediction& p) {
  return {p.volumeRendering(), p.compositingNetwork(), p.compositingRender(), p.total()};
}

// Frame 0 carries the upload (the volume stays resident); the others are medians of the
// steady frames, from kWarmUpFrames on.
Groups measuredGroups(const std::vector<nlohmann::json>& records) {
  auto stage = [](const nlohmann::json& r, const char* name) { return r["stages"].value(name, 0.0); };
  auto steady = [&](const char* name) {
    std::vector<double> v;
    for (std::size_t i = kWarmUpFrames; i < records.size(); ++i) v.push_back(stage(records[i], name));
    return medianOf(v);
  };
  const double volume = stage(records.front(), "upload") + steady("render") + steady("readback");
  const double network = steady("network");
  const double render = steady("composite-upload") + steady("blend") + steady("composite-readback");
  return {volume, network, render, volume + network + render};
}

// Each group's median over the rounds of one run.
Groups medianGroups(const std::vector<Groups>& rounds) {
  Groups median{};
  for (std::size_t group = 0; group < median.size(); ++group) {
    std::vector<double> values;
    for (const auto& round : rounds) values.push_back(round[group]);
    median[group] = medianOf(values);
  }
  return median;
}

struct Run {
  std::string scaling, compositor;
  int ranks = 0, side = 0, width = 0, height = 0, threads = 0;
  Groups measured, paper, refined;
};

std::vector<nlohmann::json> runMpi(const Run& run, int frames, const std::string& backend, const std::string& folder) {
  std::ostringstream arguments;
  arguments << "--input synthetic:field:" << run.side << " --backend " << backend << " --size " << run.width << "x"
            << run.height << " --frames " << frames << " --compositor " << run.compositor << " --threads "
            << run.threads << " --early-termination 1";
  auto records = renderRecordsOf(mpiexecSelf(run.ranks), arguments.str(), folder);
  if (records.size() <= kWarmUpFrames) fail(folder + "/timings.json", "expected a record per frame");
  return records;
}

// How a run's partials travelled (--compress left to the model), as its records say: as runs
// in most steady frames or not, the compression ratio the runs measured, and in place or not.
struct SentRuns {
  bool runs = false;
  double ratio = 0;
  bool inPlace = false;  // read where they lay (--shared-memory auto on one node)
};
SentRuns sentRuns(const std::vector<nlohmann::json>& records) {
  std::size_t with = 0, inPlace = 0;
  for (std::size_t i = kWarmUpFrames; i < records.size(); ++i) {
    with += records[i].value("compress", false) ? 1 : 0;
    inPlace += records[i].value("in_place", false) ? 1 : 0;
  }
  const std::size_t steady = records.size() - kWarmUpFrames;
  return {2 * with > steady, model::measuredRunsRatio(records, kWarmUpFrames), 2 * inPlace > steady};
}

// The prediction for a run, averaged over the cameras of its steady frames; runs as it sent them.
Groups predictRun(const Run& run, int frames, const model::Parameters& m, const model::Refinements& refine,
                  const SentRuns& runs) {
  Groups sum{};
  for (int frame = static_cast<int>(kWarmUpFrames); frame < frames; ++frame) {
    model::Problem p = runProblem(run.side, run.width, run.height, run.ranks, run.threads, frame, frames,
                                  refine.footprint || refine.rayIntersection || refine.activePixels);
    p.wireScale = model::wireScaleOf("auto", run.compositor, run.ranks);  // the runs leave --wire to auto
    p.runs = runs.runs;
    p.runsRatio = runs.ratio;
    p.inPlace = runs.inPlace;
    const Groups g = groupsOf(model::predict(m, p, run.compositor, refine));
    for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += g[i] / (frames - static_cast<double>(kWarmUpFrames));
  }
  return sum;
}

struct Sizes {
  int strongSide, strongImage, weakSide, weakImage;
};

std::vector<Run> plannedRuns(const ValidateOptions& o, const Sizes& sizes, int cores) {
  std::vector<Run> runs;
  for (const std::string scaling : {"strong", "weak"})
    for (const auto& compositor : o.compositors)
      for (int n : o.ranks) {
        Run run;
        run.scaling = scaling;
        run.compositor = compositor;
        run.ranks = n;
        run.threads = std::max(1, cores / n);  // each rank its share of the cores
        if (scaling == "strong") {
          run.side = sizes.strongSide;
          run.width = run.height = sizes.strongImage;
        } else {
          ScalingSetup setup;
          setup.scaling = "weak";
          setup.volume = Index3(sizes.weakSide);
          setup.width = setup.height = sizes.weakImage;
          const auto point = scalingPoint(setup, n);
          run.side = static_cast<int>(point.geometry.dims.x);
          run.width = point.width;
          run.height = point.height;
        }
        runs.push_back(run);
      }
  return runs;
}

double rms(const std::vector<double>& errors) {
  double sum = 0;
  for (double e : errors) sum += e * e;
  return errors.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(errors.size()));
}

void writeTable(const std::vector<Run>& runs, const ValidateOptions& o, const std::string& refinedName,
                std::ostream& out) {
  for (const std::string scaling : {"strong", "weak"}) {
    out << "\n"
        << scaling << " scaling: RMS error in seconds (paper model | refined: " << refinedName
        << ") and median relative error of the refined model\n";
    out << std::left << std::setw(12) << "stage";
    for (const auto& c : o.compositors) out << std::setw(34) << c;
    out << "\n";
    for (std::size_t group = 0; group < std::size(kGroupNames); ++group) {
      out << std::setw(12) << kGroupNames[group];
      for (const auto& c : o.compositors) {
        std::vector<double> paper, refined, relative;
        for (const auto& run : runs) {
          if (run.scaling != scaling || run.compositor != c) continue;
          const double measured = run.measured[group];
          paper.push_back(run.paper[group] - measured);
          refined.push_back(run.refined[group] - measured);
          if (measured > 1e-6) relative.push_back(std::abs(run.refined[group] - measured) / measured);
        }
        std::ostringstream cell;
        cell << std::scientific << std::setprecision(2) << rms(paper) << " | " << rms(refined) << " "
             << std::defaultfloat << std::setprecision(3) << "(" << std::fixed << std::setprecision(1)
             << 100.0 * medianOf(relative) << "%)";
        out << std::setw(34) << cell.str();
      }
      out << "\n";
    }
  }
  out << std::right;
}

void writePlots(const std::vector<Run>& runs, const ValidateOptions& o) {
  const char* colours[] = {"blue", "red", "forest-green", "purple"};
  for (const std::string scaling : {"strong", "weak"})
    for (const auto& c : o.compositors) {
      Plot plot;
      plot.title = "validate: " + scaling + " scaling, " + c + " (lines: refined model, points: measured)";
      for (std::size_t group = 0; group < std::size(kGroupNames); ++group) {
        PlotSeries predicted{std::string(kGroupNames[group]) + " predicted", colours[group], {}, {}};
        PlotSeries measured{std::string(kGroupNames[group]) + " measured", colours[group], {}, {}, true, true};
        for (const auto& run : runs) {
          if (run.scaling != scaling || run.compositor != c) continue;
          predicted.x.push_back(run.ranks);
          predicted.y.push_back(run.refined[group]);
          measured.x.push_back(run.ranks);
          measured.y.push_back(run.measured[group]);
        }
        plot.series.push_back(predicted);
        plot.series.push_back(measured);
      }
      writePlot(plot, o.out + "/validate_" + scaling + "_" + c + ".png");
    }
}

}  // namespace

int modelValidate(const ValidateOptions& options, std::ostream& out, std::ostream& err) {
  std::filesystem::create_directories(options.out);
  const int cores = model::nodeCores();
  const model::Refinements refine = model::Refinements::parse(options.refine);
  const Sizes sizes = options.quick ? Sizes{96, 256, 48, 96} : Sizes{160, 512, 80, 160};
  const int frames = options.quick ? std::min(options.frames, 5) : options.frames;
  auto runs = plannedRuns(options, sizes, cores);
  const std::string folder = options.out + "/run";
  std::filesystem::create_directories(folder);
  // Rounds over every run rather than repeats of one: this machine has slow spells, and
  // interleaving spreads them over all runs instead of biasing a few. Its speed also
  // drifts by up to a fifth over minutes, so without --calibration each round calibrates
  // first: a round's predictions and measurements see the machine at the same speed.
  std::vector<std::vector<Groups>> measured(runs.size()), paper(runs.size()), refined(runs.size());
  for (int round = 0; round < options.repeats; ++round) {
    std::string calibration = options.calibration;
    if (calibration.empty()) {
      CalibrateOptions c;
      c.backends = {options.backend};
      c.out = options.out + "/calibration/round-" + std::to_string(round + 1);
      c.quick = options.quick;
      err << "vl3: round " << round + 1 << "/" << options.repeats << ": calibrating (" << c.out << ")\n";
      std::ostringstream ignored;
      modelCalibrate(c, ignored, err);
      calibration = c.out + "/" + options.backend + ".json";
    }
    const model::Parameters m = model::readCalibration(calibration).parameters;
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const Run& run = runs[i];
      const auto records = runMpi(run, frames, options.backend, folder);
      measured[i].push_back(measuredGroups(records));
      if (round == 0 || options.calibration.empty()) {  // one calibration for all rounds: predict once
        paper[i].push_back(predictRun(run, frames, m, model::Refinements::none(), {}));
        refined[i].push_back(predictRun(run, frames, m, refine, sentRuns(records)));
      }
      err << "vl3: round " << round + 1 << "/" << options.repeats << ", " << run.scaling << " N=" << run.ranks << " "
          << run.compositor << ": measured total " << measured[i].back().back() << " s\n";
    }
  }
  nlohmann::json log = nlohmann::json::array();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    Run& run = runs[i];
    run.measured = medianGroups(measured[i]);
    run.paper = medianGroups(paper[i]);
    run.refined = medianGroups(refined[i]);
    log.push_back({{"scaling", run.scaling},
                   {"compositor", run.compositor},
                   {"ranks", run.ranks},
                   {"volume", run.side},
                   {"image", {run.width, run.height}},
                   {"threads", run.threads},
                   {"measured", run.measured},
                   {"paper", run.paper},
                   {"refined", run.refined},
                   {"rounds", {{"measured", measured[i]}, {"paper", paper[i]}, {"refined", refined[i]}}}});
  }
  std::ofstream(options.out + "/runs.json") << log.dump(1) << "\n";
  std::ostringstream table;
  const std::string calibrationText = options.calibration.empty()
                                          ? "measured before each round (" + options.out + "/calibration/round-*)"
                                          : options.calibration;
  table << "vl3 model validate: backend " << options.backend << ", calibration " << calibrationText << ", " << cores
        << " cores, frames " << frames << ", medians of " << options.repeats << " rounds"
        << (options.quick ? " (quick)" : "") << "\n"
        << "strong: synthetic:field:" << sizes.strongSide << " at " << sizes.strongImage << "x" << sizes.strongImage
        << "; weak: " << sizes.weakSide << "^3 voxels and " << sizes.weakImage << "^2 pixels per rank\n";
  writeTable(runs, options, refine.describe(), table);
  std::ofstream(options.out + "/table.txt") << table.str();
  out << table.str() << "\nruns, table and plots in " << options.out << "\n";
  writePlots(runs, options);
  return 0;
}

}  // namespace vl3::app
