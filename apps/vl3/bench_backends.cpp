// vl3 bench backends: one scene on every available backend (and under mpiexec every
// compositor), per-stage medians, samples per second and calibrated parameters side by side.
#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "model_commands.hpp"
#include "vl3/error.hpp"
#include "vl3/model/compositor_choice.hpp"
#include "vl3/model/model_calibration.hpp"
#include "vl3/pipeline/distributed.hpp"
#include "vl3/pipeline/pipeline.hpp"
#include "vl3/registry.hpp"

namespace vl3::app {
namespace {

struct Column {
  std::string backend, compositor, device;
  std::vector<nlohmann::json> records;
  std::optional<model::Parameters> calibrated;
};

double stageOf(const nlohmann::json& record, const std::string& name) { return record["stages"].value(name, 0.0); }

// Frame 0 carries the upload; the other stages are medians of the steady frames (from
// kWarmUpFrames on, or the last frame of a shorter run).
std::size_t firstSteady(const Column& c) { return std::min(kWarmUpFrames, c.records.size() - 1); }

double steadyMedian(const Column& c, const std::string& stage) {
  if (stage == "upload") return stageOf(c.records.front(), stage);
  std::vector<double> values;
  for (std::size_t i = firstSteady(c); i < c.records.size(); ++i) values.push_back(stageOf(c.records[i], stage));
  return medianOf(values);
}

double samplesPerSecond(const Column& c) {
  std::vector<double> rates;
  for (std::size_t i = firstSteady(c); i < c.records.size(); ++i) {
    const double render = stageOf(c.records[i], "render");
    if (render > 0) rates.push_back(c.records[i]["counters"].value("samples", 0.0) / render);
  }
  return medianOf(rates);
}

// The calibrated parameters shown beside the timings, in the JSON and the table.
constexpr std::pair<const char*, double model::Parameters::*> kShownParameters[] = {
    {"T_ProcessSample", &model::Parameters::T_ProcessSample},
    {"Frag_GPU", &model::Parameters::Frag_GPU},
    {"BW_SystemBus", &model::Parameters::BW_SystemBus},
    {"BW_Readback", &model::Parameters::BW_Readback},
    {"T_BlendImages", &model::Parameters::T_BlendImages},
    {"BW_Node", &model::Parameters::BW_Node},
    {"s", &model::Parameters::s}};

nlohmann::json columnJson(const Column& c) {
  nlohmann::json j = {
      {"backend", c.backend}, {"samples_per_second", samplesPerSecond(c)}, {"frames", c.records.size()}};
  if (!c.compositor.empty()) j["compositor"] = c.compositor;
  if (!c.device.empty()) j["device"] = c.device;
  for (const auto& stage : model::kPredictedStages) j["median_seconds"][stage.name] = steadyMedian(c, stage.name);
  if (c.calibrated)
    for (const auto& [name, member] : kShownParameters) j["calibration"][name] = (*c.calibrated).*member;
  return j;
}

void printTable(const std::vector<Column>& columns, const Scene& scene, int ranks, std::ostream& out) {
  out << "vl3 bench backends: " << scene.input << ", " << scene.width << "x" << scene.height << ", " << scene.frames
      << " frames, " << ranks << " rank(s); medians of the steady frames (upload: frame 0)\n\n";
  constexpr int kWidth = 24;
  auto header = [&](const std::string& label) { out << std::left << std::setw(20) << label << std::right; };
  header("");
  for (const auto& c : columns) out << std::setw(kWidth) << c.backend;
  out << "\n";
  if (ranks > 1) {
    header("compositor");
    for (const auto& c : columns) out << std::setw(kWidth) << c.compositor;
    out << "\n";
  }
  out << std::scientific << std::setprecision(3);
  for (const auto& stage : model::kPredictedStages) {
    header(std::string(stage.name) + " s");
    for (const auto& c : columns) out << std::setw(kWidth) << steadyMedian(c, stage.name);
    out << "\n";
  }
  header("samples/s");
  for (const auto& c : columns) out << std::setw(kWidth) << samplesPerSecond(c);
  out << "\n";
  for (const auto& [name, member] : kShownParameters) {
    header(name);
    for (const auto& c : columns) {
      if (c.calibrated)
        out << std::setw(kWidth) << (*c.calibrated).*member;
      else
        out << std::setw(kWidth) << "not calibrated";
    }
    out << "\n";
  }
  out << std::defaultfloat << std::setprecision(6);
  std::string lastDevice;
  for (const auto& c : columns)
    if (!c.device.empty() && c.device != lastDevice) out << c.backend << ": " << (lastDevice = c.device) << "\n";
  bool missing = false;
  for (const auto& c : columns) missing = missing || !c.calibrated;
  if (missing) out << "(parameters: run 'vl3 model calibrate' to fill the missing columns)\n";
}

}  // namespace

int benchBackends(const BenchBackendsOptions& options, Communicator* comm, std::ostream& out, std::ostream& err) {
  const auto& registries = builtinRegistries();
  const auto backends = options.backends.empty() ? registries.backends.availableNames() : options.backends;
  const int ranks = comm ? comm->size() : 1;
  const auto compositors = ranks > 1 ? registries.compositors.availableNames() : std::vector<std::string>{""};
  std::vector<Column> columns;
  for (const auto& backend : backends) {
    const std::string calibrationFile = options.calibrations + "/" + backend + ".json";
    std::optional<model::Parameters> calibrated;
    if ((!comm || comm->rank() == 0) && std::filesystem::exists(calibrationFile))
      calibrated = model::readCalibration(calibrationFile).parameters;
    for (const auto& compositor : compositors) {
      Scene scene = options.scene;
      scene.backend = backend;
      scene.out.clear();
      scene.timings.clear();
      if (!compositor.empty()) scene.compositor = compositor;
      if (!comm || comm->rank() == 0)
        err << "vl3: bench " << backend << (compositor.empty() ? "" : " " + compositor) << "\n";
      const auto reports =
          comm ? runDistributedScene(registries, scene, *comm, {}, model::compositorChooser(registries, scene))
               : runScene(registries, scene, {});
      if (comm && comm->rank() != 0) continue;
      Column column{backend, compositor, reports.front().record.value("device", ""), {}, calibrated};
      for (const auto& report : reports) column.records.push_back(report.record);
      columns.push_back(std::move(column));
    }
  }
  if (comm && comm->rank() != 0) return 0;
  if (options.json) {
    nlohmann::json all = nlohmann::json::array();
    for (const auto& c : columns) all.push_back(columnJson(c));
    out << all.dump(2) << "\n";
  } else {
    printTable(columns, options.scene, ranks, out);
  }
  return 0;
}

}  // namespace vl3::app
