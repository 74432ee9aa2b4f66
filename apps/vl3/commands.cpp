// Implementation of vl3 render, info and --list-backends on top of the core pipeline.
// Output goes to the given streams; errors propagate as vl3::Error.
#include "commands.hpp"

#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <ostream>

#include "vl3/decomposition.hpp"
#include "vl3/model/compositor_choice.hpp"
#include "vl3/model/model_calibration.hpp"
#include "vl3/pipeline/distributed.hpp"
#include "vl3/pipeline/pipeline.hpp"
#include "vl3/registry.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3::app {

namespace {

// One line per entry: its name, then its summary, or why it cannot run here (one left out of
// the build says which option turns it on).
template <class Registry>
void listEntries(std::ostream& out, const Registry& registry, int width) {
  for (const auto* entry : registry.entries()) {
    std::string whyNot;
    const bool available = entry->available(whyNot);
    out << "  " << std::left << std::setw(width) << entry->name << (available ? entry->summary : whyNot) << "\n";
  }
}

}  // namespace

int listBackends(std::ostream& out) {
  const Registries& registries = builtinRegistries();
  out << "backends (auto picks the first available):\n";
  for (const auto* entry : registries.backends.entries()) {
    std::string whyNot;
    const bool available = entry->available(whyNot);
    out << "  " << std::left << std::setw(12) << entry->name << std::setw(15)
        << (available ? "available" : "unavailable") << (available ? entry->summary : whyNot) << "\n";
    if (entry->details)
      for (const auto& line : entry->details()) out << "      " << line << "\n";
  }
  out << "compositors (under mpiexec; auto picks the first):\n";
  listEntries(out, registries.compositors, 22);
  out << "blend engines (--blend-engine, under mpiexec):\n";
  listEntries(out, registries.blenders, 12);
  out << "loaders:\n";
  listEntries(out, registries.loaders, 12);
  return 0;
}

namespace {

void printSummary(const Scene& scene, const std::vector<FrameReport>& reports, std::ostream& out) {
  {
    out << "backend " << reports.front().record["backend"].get<std::string>() << ", " << scene.width << "x"
        << scene.height << ", " << scene.frames << " frame(s)";
    if (!scene.out.empty())
      out << " -> " << frameOutputPath(scene.out, 0, scene.frames) << (scene.frames > 1 ? " ..." : "");
    out << "\n" << formatTimingTable(reports);
    if (!scene.timings.empty()) out << "timings written to " << scene.timings << "\n";
  }
}

}  // namespace

namespace {

// The variant line of --verbose: the effects' kernel variant and the backend that ran it.
void printVariant(const FrameReport& report, std::ostream& err) {
  err << "vl3: kernel variant '" << report.record["effects"].get<std::string>() << "' on backend "
      << report.record["backend"].get<std::string>() << "\n";
}

}  // namespace

int render(const Scene& scene, bool quiet, std::ostream& out, std::ostream& err, bool verbose) {
  // One process: the compositor matters only across ranks, but a wrong name is still an error.
  builtinRegistries().compositors.resolve(scene.compositor, "compositor");
  const auto reports = runScene(builtinRegistries(), scene, [&](const std::string& line) { err << line << "\n"; });
  if (verbose) printVariant(reports.front(), err);
  if (!quiet) printSummary(scene, reports, out);
  return 0;
}

int runAsRank(Communicator& comm, const std::function<int()>& body, const std::function<void(int)>& abortAll) {
  try {
    return body();
  } catch (const AgreedError& e) {
    if (comm.rank() == 0) std::cerr << "vl3: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "vl3: error: rank " << comm.rank() << ": " << e.what() << "\n";
    abortAll(1);
    return 1;
  }
}

int renderDistributed(const Scene& scene, Communicator& comm, bool quiet, std::ostream& out, std::ostream& err,
                      bool verbose) {
  const auto reports = runDistributedScene(
      builtinRegistries(), scene, comm, [&](const std::string& line) { err << line << "\n"; },
      model::compositorChooser(builtinRegistries(), scene));
  if (comm.rank() == 0 && verbose) printVariant(reports.front(), err);
  if (comm.rank() == 0 && !quiet) {
    out << comm.size() << " ranks, compositor " << reports.front().record["compositor"].get<std::string>() << "\n";
    printSummary(scene, reports, out);
  }
  return 0;
}

int info(const std::string& path, const LoadOptions& options, int bins, std::ostream& out) {
  const auto loader = selectLoader(builtinRegistries(), path, options);
  StageTimer timer;
  Volume volume;
  measureLoad(timer, [&] { volume = loader->load(path, options); });
  const FileDescription description = loader->describe(path, options);  // after the load: it says what was read
  const Geometry& g = volume.geometry();
  const ValueRange range = computeRange(volume);
  out << "file     " << path << "\n";
  out << "loader   " << loader->name() << " (read " << timer.counter("load_bytes") << " bytes in "
      << timer.seconds(stage::load) << " s, " << timer.counter("load_mb_per_s") << " MB/s)\n";
  if (!description.arrays.empty()) {
    out << "arrays   " << description.arrays.size() << "\n";
    for (std::size_t i = 0; i < description.arrays.size(); ++i) {
      const ArrayInfo& array = description.arrays[i];
      const bool chosen = description.chosenIndex >= 0 ? static_cast<std::size_t>(description.chosenIndex) == i
                                                       : array.name == description.chosen;
      out << "  " << (chosen ? "* " : "  ") << "#" << i << " " << array.name << "  "
          << (array.association.empty() ? "" : array.association + " data, ") << array.type << ", " << array.components
          << " component(s)\n";
      for (const auto& detail : array.details) out << "        " << detail << "\n";
    }
  }
  for (const auto& note : description.notes) out << "note     " << note << "\n";
  out << "dims     " << g.dims.x << " x " << g.dims.y << " x " << g.dims.z << " (" << volume.voxelCount()
      << " voxels)\n";
  out << "type     " << voxelTypeName(volume.type()) << " (" << volume.storageBytes() << " bytes)\n";
  if (const SparseField* field = volume.sparse())
    out << "sparse   " << field->levels().size() << " level(s), " << field->pageCount() << " pages, "
        << field->brickCount() << " bricks: " << field->byteSize() << " bytes, "
        << 100.0 * static_cast<double>(field->byteSize()) / static_cast<double>(4 * volume.voxelCount())
        << "% of dense float32\n";
  if (description.activeVoxels)
    out << "active   " << *description.activeVoxels << " voxels, "
        << 100.0 * static_cast<double>(*description.activeVoxels) / static_cast<double>(volume.voxelCount())
        << "% of the box vl3 renders\n";
  out << "spacing  " << g.spacing.x << " " << g.spacing.y << " " << g.spacing.z << "\n";
  out << "origin   " << g.origin.x << " " << g.origin.y << " " << g.origin.z << "\n";
  out << "range    " << range.min << " .. " << range.max << "\n";
  if (range.nonFiniteCount > 0)
    out << "nonfinite " << range.nonFiniteCount << " voxels (NaN/Inf, rendered transparent)\n";
  const Histogram histogram = computeHistogram(volume, range, bins);
  const auto peak = std::max<std::int64_t>(1, *std::max_element(histogram.counts.begin(), histogram.counts.end()));
  out << "histogram (" << bins << " bins)\n";
  const double width = (range.max - range.min) / bins;
  for (int i = 0; i < bins; ++i) {
    const auto count = histogram.counts[static_cast<std::size_t>(i)];
    out << "  " << std::setw(12) << range.min + width * i << " " << std::setw(12) << count << " "
        << std::string(static_cast<std::size_t>(40 * count / peak), '#') << "\n";
  }
  return 0;
}

namespace {

// Bytes each rank holds: its block with ghosts, its partial image, and what its
// compositor keeps at once (serial direct-send's root holds every received frame).
struct RankMemory {
  double block = 0, images = 0, compositing = 0;
};
RankMemory memoryPerRank(const Geometry& geometry, VoxelType type, int ranks, int width, int height,
                         const std::string& compositor) {
  RankMemory m;
  const Decomposition decomposition(geometry.dims, ranks);
  for (const auto& b : decomposition.blocks()) {
    const Index3 extent = b.dataHi - b.dataLo + Index3(1);
    m.block = std::max(m.block, static_cast<double>(extent.x) * static_cast<double>(extent.y) *
                                    static_cast<double>(extent.z) * static_cast<double>(voxelSize(type)));
  }
  const double frame = static_cast<double>(width) * height * sizeof(Rgba);
  m.images = 2 * frame;  // the partial image and rank 0's result
  const ExchangeShape* shape = model::exchangeShape(compositor);
  const bool gathers = shape && shape->kind == ExchangeShape::Kind::Gather;  // every image on the root
  if (ranks > 1) m.compositing = gathers ? (ranks - 1) * frame : frame;
  return m;
}

std::string mebibytes(double bytes) {
  std::ostringstream text;
  text << std::fixed << std::setprecision(1) << bytes / (1024.0 * 1024.0) << " MiB";
  return text.str();
}

}  // namespace

int dryRun(const Scene& scene, int ranks, std::ostream& out) {
  const auto& registries = builtinRegistries();
  const std::string backend = registries.backends.resolve(scene.backend, "backend").name;
  const std::string calibration = scene.calibration.empty() ? "calibration/" + backend + ".json" : scene.calibration;
  if (!std::filesystem::exists(calibration))
    fail("--dry-run", "needs a calibration of this machine: none at " + calibration +
                          " (run 'vl3 model calibrate', or pass --calibration FILE)");
  const auto loader = selectLoader(registries, scene.input, scene.load);
  auto info = loader->probe(scene.input, scene.load);
  if (!info) {
    const Volume volume = loader->load(scene.input, scene.load);
    info = VolumeInfo{volume.geometry(), volume.type()};
  }
  const auto parameters = model::readCalibration(calibration).parameters;
  const double aspect = static_cast<double>(scene.width) / scene.height;
  const double threads = model::lanesPerRank(scene.threads);
  const auto names = model::modelledAmong(registries.compositors.availableNames());
  const auto predictions = model::predictFrame(
      parameters, info->geometry, scene.width, scene.height, scene.step, ranks, threads,
      frameCamera(scene.camera, info->geometry, aspect, 0, scene.frames), scene.compress, names,
      model::writtenCodec(parameters, scene.out), scene.encodeOn == "root", scene.wire, scene.sharedMemory != "off");
  const auto& g = info->geometry;
  out << "dry run (nothing rendered): " << scene.input << ", " << g.dims.x << "x" << g.dims.y << "x" << g.dims.z << " "
      << voxelTypeName(info->type) << ", " << scene.width << "x" << scene.height << ", " << ranks << " rank(s) of "
      << threads << " thread(s), backend " << backend << "\n"
      << "calibration " << calibration << " (" << parameters.name << "), every refinement on\n\n"
      << std::left << std::setw(22) << "predicted seconds";
  for (const auto& p : predictions) out << std::setw(22) << p.compositor;
  out << "\n";
  for (const auto& stage : model::kPredictedStages) {
    out << std::setw(22) << stage.name;
    for (const auto& p : predictions) out << std::setw(22) << p.stages.*(stage.seconds);
    out << "\n";
  }
  out << std::setw(22) << "frame (steady)";
  for (const auto& p : predictions) out << std::setw(22) << p.stages.total() - p.stages.upload;
  out << "\n" << std::setw(22) << "memory per rank";
  for (const auto& p : predictions) {
    const auto m = memoryPerRank(g, info->type, ranks, scene.width, scene.height, p.compositor);
    out << std::setw(22) << mebibytes(m.block + m.images + m.compositing);
  }
  const auto m = memoryPerRank(g, info->type, ranks, scene.width, scene.height, "");  // block and images
  out << std::right << "\n\nmemory: block with ghosts " << mebibytes(m.block) << " (device backends hold it again on "
      << "the device), partial image and result " << mebibytes(m.images) << ", compositing as listed\n"
      << "--compositor auto with this calibration would pick " << model::fastest(predictions).compositor << "\n";
  return 0;
}

}  // namespace vl3::app
