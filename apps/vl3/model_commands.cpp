// vl3 model predict: per-stage predictions of strong and weak scaling as a table, JSON
// and plots in the style of the paper's Figures 2 and 3.
#include "model_commands.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <ostream>

#include "plot.hpp"
#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/model/model_calibration.hpp"

namespace vl3::app {

namespace {

// The paper's configurations (section 5).
constexpr int kPaperStrongSide = 2048, kPaperStrongImage = 2048;
constexpr int kPaperWeakSide = 512, kPaperWeakImage = 512;

// Weak scaling doubles the image's width, then its height, alternately (paper: 1024 x
// 512 for 2 GPUs, 8192 x 4096 for 128).
void weakImage(int perRankWidth, int perRankHeight, int ranks, int& width, int& height) {
  width = perRankWidth;
  height = perRankHeight;
  double rest = ranks;
  for (int i = 0; rest >= 2.0; ++i, rest /= 2.0) (i % 2 == 0 ? width : height) *= 2;
  // Rank counts that are not powers of two keep pixels per rank near the target.
  const double scale = std::sqrt(rest);
  width = static_cast<int>(std::lround(width * scale));
  height = static_cast<int>(std::lround(height * scale));
}

}  // namespace

ScalingPoint scalingPoint(const ScalingSetup& setup, int ranks) {
  if (ranks < 1) fail("--ranks", "rank counts must be at least 1");
  ScalingPoint point;
  const bool weak = setup.scaling == "weak";
  if (!weak && setup.scaling != "strong")
    fail("--scaling", "expected strong, weak or both, got '" + setup.scaling + "'");
  Index3 dims = setup.volume;
  if (dims.x <= 0) dims = Index3(weak ? kPaperWeakSide : kPaperStrongSide);
  int width = setup.width > 0 ? setup.width : (weak ? kPaperWeakImage : kPaperStrongImage);
  int height = setup.height > 0 ? setup.height : (weak ? kPaperWeakImage : kPaperStrongImage);
  if (weak) {
    // N ranks of dims each: a cube of the same aspect, N times the voxels (645^3 for 2 x 512^3).
    const double grow = std::cbrt(static_cast<double>(ranks));
    dims = Index3(glm::dvec3(dims) * grow + 0.5);
    weakImage(width, height, ranks, width, height);
  }
  point.geometry.dims = dims;
  point.width = width;
  point.height = height;
  model::Problem& p = point.problem;
  p.N = ranks;
  p.V_Total = static_cast<double>(dims.x) * static_cast<double>(dims.y) * static_cast<double>(dims.z);
  p.I_Output = static_cast<double>(width) * height;
  // "Every rendering node samples each voxel at least once": a ray crosses one block,
  // of side V_rank^(1/3), at `step` voxels per sample.
  p.Samples_Ray = std::cbrt(p.V_Total / ranks) / setup.step;
  p.ranksPerNode = 1;
  p.codec = setup.codec;
  p.encodeOnRoot = setup.encodeOnRoot;
  return point;
}

model::Problem runProblem(int side, int width, int height, int ranks, int threads, int frame, int frames,
                          bool footprints) {
  model::Problem p;
  p.N = ranks;
  p.V_Total = std::pow(static_cast<double>(side), 3.0);
  p.I_Output = static_cast<double>(width) * height;
  p.Samples_Ray = std::cbrt(p.V_Total / p.N);
  p.ranksPerNode = ranks;
  p.threadsPerRank = threads;
  if (footprints) {
    Geometry geometry;
    geometry.dims = Index3(side);
    const Camera camera = frameCamera(CameraSpec{}, geometry, static_cast<double>(width) / height, frame, frames);
    model::measureBlockFootprints(p, geometry, camera, width, height, 1.0);
  }
  return p;
}

std::string selfCommand() {
  std::error_code error;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", error);
  std::string quoted = "'";  // appended piecewise: GCC 12 warns (-Wrestrict) on a + chain here
  quoted += error ? std::string("vl3") : self.string();
  quoted += "'";
  return quoted;
}

std::string mpiexecSelf(int ranks) {
  return "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpiexec --oversubscribe --bind-to none -n " +
         std::to_string(ranks) + " " + selfCommand();
}

std::vector<nlohmann::json> renderRecordsOf(const std::string& launcher, const std::string& arguments,
                                            const std::string& folder) {
  const std::string timings = folder + "/timings.json", log = folder + "/log.txt";
  std::filesystem::remove(timings);
  const std::string command = launcher + " render " + arguments + " --quiet --out '" + folder +
                              "/frame.png' --timings '" + timings + "' > '" + log + "' 2>&1";
  if (std::system(command.c_str()) != 0) fail("vl3 model", "the run failed: " + command + "\n" + readTextFile(log));
  return readRecords(timings);
}

std::vector<nlohmann::json> readRecords(const std::string& path, std::size_t skip) {
  std::ifstream in(path);
  if (!in) fail(path, "cannot open the timing records");
  std::vector<nlohmann::json> records;
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    if (line.empty() || number <= skip) continue;
    try {
      records.push_back(nlohmann::json::parse(line));
    } catch (const nlohmann::json::exception&) {
      fail(path, "line " + std::to_string(number) + " is not a JSON record");
    }
  }
  return records;
}

model::Parameters machineParameters(const std::string& machine, const std::string& calibration) {
  if (!calibration.empty()) return model::readCalibration(calibration).parameters;
  if (machine == "tukey") return model::tukey().parameters;
  fail("--machine", "unknown machine '" + machine + "' (built in: tukey; or pass --calibration FILE)");
}

namespace {

std::vector<int> defaultRanks() {
  std::vector<int> ranks;
  for (int n = 1; n <= 128; n *= 2) ranks.push_back(n);
  return ranks;
}

struct Row {
  int ranks;
  ScalingPoint point;
  model::Prediction prediction;
};

std::vector<Row> predictStudy(const model::Parameters& m, const ScalingSetup& setup, const std::vector<int>& ranks,
                              const std::string& compositor, const model::Refinements& refine) {
  std::vector<Row> rows;
  for (int n : ranks) {
    Row row{n, scalingPoint(setup, n), {}};
    if (refine.footprint || refine.rayIntersection) {
      const Camera camera =
          frameCamera(CameraSpec{}, row.point.geometry, static_cast<double>(row.point.width) / row.point.height, 0, 1);
      model::measureBlockFootprints(row.point.problem, row.point.geometry, camera, row.point.width, row.point.height,
                                    setup.step);
    }
    row.prediction = model::predict(m, row.point.problem, compositor, refine);
    rows.push_back(row);
  }
  return rows;
}

void printStudy(const std::vector<Row>& rows, const std::string& title, bool streaming, std::ostream& out) {
  out << title << "\n";
  out << std::setw(6) << "N" << std::setw(16) << "volume" << std::setw(12) << "image" << std::setw(12) << "upload"
      << std::setw(12) << "render" << std::setw(12) << "readback" << std::setw(12) << "vol.rend." << std::setw(12)
      << "comp.net." << std::setw(12) << "comp.rend.";
  if (streaming) out << std::setw(12) << "encode" << std::setw(12) << "stream";
  out << std::setw(12) << "total"
      << "\n";
  for (const auto& row : rows) {
    const auto& g = row.point.geometry;
    const auto& p = row.prediction;
    std::ostringstream volume, image;
    volume << g.dims.x << "x" << g.dims.y << "x" << g.dims.z;
    image << row.point.width << "x" << row.point.height;
    out << std::setw(6) << row.ranks << std::setw(16) << volume.str() << std::setw(12) << image.str() << std::scientific
        << std::setprecision(3);
    for (double v :
         {p.upload, p.render, p.readback, p.volumeRendering(), p.compositingNetwork(), p.compositingRender()})
      out << std::setw(12) << v;
    if (streaming) out << std::setw(12) << p.encode << std::setw(12) << p.stream;
    out << std::setw(12) << p.total();
    out << std::defaultfloat << std::setprecision(6) << "\n";
  }
  out << "(seconds per frame; vol.rend. = upload + render + readback, comp.rend. = composite-upload + blend + "
         "composite-readback"
      << (streaming ? "; encode and stream: T_Encode and T_Stream, each rank's share to rank 0" : "") << ")\n\n";
}

nlohmann::json stagesJson(const model::Prediction& p) {
  nlohmann::json stages;
  for (const auto& stage : model::kPredictedStages) stages[stage.name] = p.*(stage.seconds);
  return stages;
}

nlohmann::json studyJson(const std::vector<Row>& rows) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& row : rows) {
    const auto& p = row.prediction;
    list.push_back({{"ranks", row.ranks},
                    {"volume", {row.point.geometry.dims.x, row.point.geometry.dims.y, row.point.geometry.dims.z}},
                    {"image", {row.point.width, row.point.height}},
                    {"stages", stagesJson(p)},
                    {"volume_rendering", p.volumeRendering()},
                    {"compositing_network", p.compositingNetwork()},
                    {"compositing_render", p.compositingRender()},
                    {"total", p.total()}});
  }
  return list;
}

}  // namespace

// The paper's colours: volume rendering blue, network red, compositing render green, total purple.
Plot stagePlot(const std::string& title, const std::vector<int>& ranks, const std::vector<double>& volume,
               const std::vector<double>& network, const std::vector<double>& render,
               const std::vector<double>& total) {
  Plot plot;
  plot.title = title;
  std::vector<double> x(ranks.begin(), ranks.end());
  plot.series = {{"volume rendering", "blue", x, volume},
                 {"compositing network", "red", x, network},
                 {"compositing render", "forest-green", x, render},
                 {"total", "purple", x, total}};
  return plot;
}

int modelPredict(const PredictOptions& options, std::ostream& out) {
  const model::Parameters m = machineParameters(options.machine, options.calibration);
  const model::Refinements refine = model::Refinements::parse(options.refine);
  const auto ranks = options.ranks.empty() ? defaultRanks() : options.ranks;
  if (!options.setup.codec.empty()) model::codecCost(m, options.setup.codec);  // refused before any output
  auto compositors = options.compositors;
  if (compositors.empty()) compositors = model::papersCompositors();
  std::vector<std::string> scalings{options.setup.scaling};
  if (options.both) scalings = {"strong", "weak"};
  if (!options.plotDir.empty()) std::filesystem::create_directories(options.plotDir);
  nlohmann::json all = {{"machine", m.name}, {"refinements", refine.describe()}, {"studies", nlohmann::json::array()}};
  if (!options.json) out << "machine: " << m.name << "\nrefinements: " << refine.describe() << "\n\n";
  for (const auto& scaling : scalings) {
    ScalingSetup setup = options.setup;
    setup.scaling = scaling;
    model::Parameters machine = m;
    if (setup.voxelBytes > 0) machine.d_voxel = setup.voxelBytes;
    for (const auto& compositor : compositors) {
      const auto rows = predictStudy(machine, setup, ranks, compositor, refine);
      const std::string title = scaling + " scaling, " + compositor +
                                (setup.codec.empty() ? ""
                                                     : ", frames streamed as " + setup.codec +
                                                           (setup.encodeOnRoot ? " (encoded on rank 0)" : ""));
      if (options.json)
        all["studies"].push_back({{"scaling", scaling}, {"compositor", compositor}, {"rows", studyJson(rows)}});
      else
        printStudy(rows, title, !setup.codec.empty(), out);
      if (options.plotDir.empty()) continue;
      std::vector<double> volume, network, render, total;
      for (const auto& row : rows) {
        volume.push_back(row.prediction.volumeRendering());
        network.push_back(row.prediction.compositingNetwork());
        render.push_back(row.prediction.compositingRender());
        total.push_back(row.prediction.total());
      }
      const std::string png = options.plotDir + "/predict_" + scaling + "_" + compositor + ".png";
      writePlot(stagePlot("model: " + title + " (" + m.name.substr(0, m.name.find(' ')) + ")", ranks, volume, network,
                          render, total),
                png);
      if (!options.json) out << "plot written to " << png << "\n\n";
    }
  }
  if (options.json) out << all.dump(2) << "\n";
  return 0;
}

}  // namespace vl3::app
