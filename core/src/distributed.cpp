// Distributed pipeline. Failures that a rank can report (bad file, no memory, no
// backend) are agreed on at phase boundaries, so every rank exits cleanly and rank 0
// prints the failing rank's message; the rest is timed like the single-rank pipeline.
#include "vl3/distributed.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <limits>
#include <new>
#include <sstream>

#include "vl3/io.hpp"
#include "vl3/model_calibration.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {
namespace {

constexpr int kScatterTag = 20;

// Testing aid: VL3_FAULT_RANK=r makes rank r fail in phase VL3_FAULT_PHASE (load, render
// or composite; default load), the way an unreadable file or a lost device would.
void injectFault(const Communicator& comm, const char* phase) {
  const char* rank = std::getenv("VL3_FAULT_RANK");
  if (!rank || std::atoi(rank) != comm.rank()) return;
  const char* wanted = std::getenv("VL3_FAULT_PHASE");
  if (std::string(wanted ? wanted : "load") == phase)
    throw Error(std::string("injected fault in phase ") + phase + " (VL3_FAULT_RANK)");
}

Message toMessage(const std::string& text) {
  const auto* bytes = reinterpret_cast<const std::byte*>(text.data());
  return Message(bytes, bytes + text.size());
}

std::string toText(const Message& message) {
  return std::string(reinterpret_cast<const char*>(message.data()), message.size());
}

// Every rank must have parsed the same scene; the output paths may differ.
void checkSameScene(Communicator& comm, const Scene& scene) {
  nlohmann::json mine = sceneToJson(scene);
  mine.erase("out");  // only rank 0 writes
  const auto all = comm.allGather(toMessage(mine.dump()));
  for (int r = 1; r < comm.size(); ++r)
    if (all[static_cast<std::size_t>(r)] != all[0])
      throw AgreedError("rank " + std::to_string(r) +
                        ": its scene differs from rank 0's (same scene file and flags "
                        "on every rank are required)");
}

nlohmann::json infoJson(const VolumeInfo& info) {
  const Geometry& g = info.geometry;
  return {{"dims", {g.dims.x, g.dims.y, g.dims.z}},
          {"spacing", {g.spacing.x, g.spacing.y, g.spacing.z}},
          {"origin", {g.origin.x, g.origin.y, g.origin.z}},
          {"type", static_cast<int>(info.type)}};
}

VolumeInfo infoFromJson(const nlohmann::json& j) {
  VolumeInfo info;
  for (int a = 0; a < 3; ++a) {
    info.geometry.dims[a] = j["dims"][static_cast<std::size_t>(a)].get<std::int64_t>();
    info.geometry.spacing[a] = j["spacing"][static_cast<std::size_t>(a)].get<double>();
    info.geometry.origin[a] = j["origin"][static_cast<std::size_t>(a)].get<double>();
  }
  info.type = static_cast<VoxelType>(j["type"].get<int>());
  return info;
}

// This rank's block: read by region where the loader can, else read on rank 0 and scattered.
Block loadMyBlock(const Registries& registries, const Scene& scene, Communicator& comm,
                  std::unique_ptr<Decomposition>& decomposition) {
  std::unique_ptr<Loader> loader;
  std::optional<VolumeInfo> info;
  agreeOnPhase(comm, [&] {
    injectFault(comm, "load");
    loader = selectLoader(registries, scene.input, scene.load);
    info = loader->probe(scene.input, scene.load);
  });
  const bool byRegion = info.has_value();
  const auto votes = comm.allGather(Message{byRegion ? std::byte{1} : std::byte{0}});
  if (std::any_of(votes.begin(), votes.end(), [](const Message& m) { return m.front() == std::byte{0}; })) {
    // Scatter: rank 0 reads the whole volume and sends every rank its block.
    Volume whole;
    agreeOnPhase(comm, [&] {
      if (comm.rank() == 0) whole = loader->load(scene.input, scene.load);
    });
    const auto shared =
        comm.allGather(comm.rank() == 0 ? toMessage(infoJson({whole.geometry(), whole.type()}).dump()) : Message{});
    info = infoFromJson(nlohmann::json::parse(toText(shared[0])));
    agreeOnPhase(comm, [&] {
      decomposition =
          std::make_unique<Decomposition>(info->geometry.dims, comm.size(), scene.effects.ghostVoxels(scene.step));
    });
    if (comm.rank() == 0) {
      for (int r = 1; r < comm.size(); ++r) {
        const Block block = extractBlock(whole, *decomposition, r);
        comm.send(r, kScatterTag, Message(block.data.bytes(), block.data.bytes() + block.data.byteSize()));
      }
      comm.flush();
      return extractBlock(whole, *decomposition, 0);
    }
    const BlockExtent& extent = decomposition->blocks()[static_cast<std::size_t>(comm.rank())];
    const Geometry local = regionGeometry(info->geometry, extent.dataLo, extent.dataHi);
    Message bytes = comm.receive(0, kScatterTag);
    return Block{extent, Volume(local, info->type, std::make_shared<std::vector<std::byte>>(std::move(bytes))),
                 info->geometry};
  }
  Block block;
  agreeOnPhase(comm, [&] {
    decomposition =
        std::make_unique<Decomposition>(info->geometry.dims, comm.size(), scene.effects.ghostVoxels(scene.step));
    block.extent = decomposition->blocks()[static_cast<std::size_t>(comm.rank())];
    block.global = info->geometry;
    block.data = loader->loadRegion(scene.input, scene.load, block.extent.dataLo, block.extent.dataHi);
  });
  return block;
}

// The data range over all ranks (ghost layers overlap, which does not matter for a range).
ValueRange globalRange(Communicator& comm, const Volume& data) {
  const ValueRange mine = computeRange(data);
  const double values[2] = {mine.finiteCount ? mine.min : std::numeric_limits<double>::infinity(),
                            mine.finiteCount ? mine.max : -std::numeric_limits<double>::infinity()};
  Message message(sizeof values);
  std::memcpy(message.data(), values, sizeof values);
  ValueRange range;
  range.min = std::numeric_limits<double>::infinity();
  range.max = -range.min;
  for (const auto& part : comm.allGather(message)) {
    double theirs[2];
    std::memcpy(theirs, part.data(), sizeof theirs);
    range.min = std::min(range.min, theirs[0]);
    range.max = std::max(range.max, theirs[1]);
  }
  if (range.min > range.max) range.min = range.max = 0.0;
  return range;
}

// Rank 0's record: per-stage max over ranks as "stages" (the critical path), with
// min/mean/max beside it; counters summed over ranks, and each one's largest rank's value.
nlohmann::json reduceRecords(Communicator& comm, const nlohmann::json& mine) {
  const auto all = comm.allGather(toMessage(mine.dump()));
  if (comm.rank() != 0) return {};
  std::vector<nlohmann::json> records;
  for (const auto& part : all) records.push_back(nlohmann::json::parse(toText(part)));
  nlohmann::json record = records.front();
  nlohmann::json stages, minimum, mean, maximum, counters = nlohmann::json::object(),
                                                 largest = nlohmann::json::object();
  for (const auto name : kStageNames) {
    const std::string key(name);
    double lo = std::numeric_limits<double>::infinity(), hi = 0.0, sum = 0.0;
    for (const auto& r : records) {
      const double v = r["stages"][key].get<double>();
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      sum += v;
    }
    stages[key] = hi;
    minimum[key] = lo;
    maximum[key] = hi;
    mean[key] = sum / static_cast<double>(records.size());
  }
  for (const auto& r : records)
    for (const auto& [key, value] : r["counters"].items()) {
      counters[key] = counters.value(key, 0.0) + value.get<double>();
      largest[key] = std::max(largest.value(key, 0.0), value.get<double>());
    }
  record["stages"] = stages;
  record["stages_across_ranks"] = {{"min", minimum}, {"mean", mean}, {"max", maximum}};
  record["counters"] = counters;
  record["counters_max_rank"] = largest;
  double total = 0.0;
  for (const auto& [key, value] : stages.items()) total += value.get<double>();
  record["total_seconds"] = total;
  return record;
}

}  // namespace

void agreeOnPhase(Communicator& comm, const std::function<void()>& phase) {
  std::string failure;
  try {
    phase();
  } catch (const std::bad_alloc&) {
    failure = "out of memory";
  } catch (const std::exception& e) {
    failure = e.what();
    if (failure.empty()) failure = "unknown error";
  }
  const auto all = comm.allGather(toMessage(failure));
  for (int r = 0; r < comm.size(); ++r) {
    const std::string theirs = toText(all[static_cast<std::size_t>(r)]);
    if (theirs.rfind("rank ", 0) == 0) throw AgreedError(theirs);  // already attributed
    if (!theirs.empty()) throw AgreedError("rank " + std::to_string(r) + ": " + theirs);
  }
}

// --compositor auto with a calibration: the compositor the model predicts fastest for
// this volume, image, rank count and first camera. Without one: the first registered.
std::string chooseCompositor(const Registries& registries, const Scene& scene, const Geometry& geometry, int ranks,
                             nlohmann::json& why) {
  if (scene.compositor != "auto" || scene.calibration.empty())
    return registries.compositors.resolve(scene.compositor, "compositor").name;
  const auto calibration = model::readCalibration(scene.calibration);
  const double aspect = static_cast<double>(scene.width) / scene.height;
  // A rank renders with --threads lanes, or all cores when it is 0, as the backends do.
  const auto predictions = model::predictFrame(calibration.parameters, geometry, scene.width, scene.height, scene.step,
                                               ranks, model::lanesPerRank(scene.threads),
                                               frameCamera(scene.camera, geometry, aspect, 0, scene.frames),
                                               scene.compress, registries.compositors.availableNames());
  const auto& best = model::fastest(predictions);
  why = {
      {"calibration", scene.calibration}, {"chosen", best.compositor}, {"predicted_total", nlohmann::json::object()}};
  for (const auto& p : predictions) why["predicted_total"][p.compositor] = p.stages.total();
  return best.compositor;
}

std::vector<FrameReport> runDistributedScene(const Registries& registries, const Scene& scene, Communicator& comm,
                                             const std::function<void(const std::string&)>& progress) {
  agreeOnPhase(comm, [&] {
    checkImageSize(scene.width, scene.height, "--size");
    if (!(scene.step > 0.0)) fail("--step", "sample spacing must be a positive number");
    if (scene.frames < 1) fail("--frames", "frame count must be at least 1");
    if (scene.threads < 0) fail("--threads", "thread count must be 0 (all cores) or more");
  });
  checkSameScene(comm, scene);
  requireEffectsFeasible(scene.effects, comm.size(), "ranks");
  StageTimer setup;
  std::unique_ptr<Decomposition> decomposition;
  Block block;
  measureLoad(setup, [&] {
    block = loadMyBlock(registries, scene, comm, decomposition);
    if (scene.densify) block.data = densify(block.data);
  });
  setup.count("volume_bytes", static_cast<double>(block.data.storageBytes()));
  const ValueRange range = globalRange(comm, block.data);
  const TransferFunction tf = sceneTransferFunction(scene, range);
  const RenderParams params = renderParams(scene, tf);
  std::unique_ptr<Renderer> renderer;
  std::unique_ptr<Compositor> compositor;
  std::unique_ptr<BlendEngine> blendEngine;
  std::string compositorName;
  nlohmann::json autoChoice;  // why --compositor auto chose what it did
  agreeOnPhase(comm, [&] {
    renderer = registries.backends.create(scene.backend, "backend", scene.device);
    const auto& entry = registries.compositors.resolve(
        chooseCompositor(registries, scene, block.global, comm.size(), autoChoice), "compositor");
    compositorName = entry.name;
    compositor = entry.factory({});
    compositor->check(comm.size(), CompositeOptions{scene.radixK, scene.compress});
    blendEngine = registries.blenders.create(scene.blendEngine, "blend engine", scene.device);
    renderer->setVolume(block, setup);
    requireSupported(*renderer, params, block.data.sparse() != nullptr);
  });
  const CompositeOptions options{scene.radixK, scene.compress, blendEngine.get()};
  const double aspect = static_cast<double>(scene.width) / scene.height;
  std::vector<FrameReport> reports;
  std::string lines;
  for (int frame = 0; frame < scene.frames; ++frame) {
    FrameReport report;
    report.frame = frame;
    if (frame == 0) report.timer.merge(setup);
    const double sentBefore = comm.bytesSent(), receivedBefore = comm.bytesReceived(),
                 messagesBefore = comm.messagesSent();
    const Camera camera = frameCamera(scene.camera, block.global, aspect, frame, scene.frames);
    Image partial(scene.width, scene.height), result(scene.width, scene.height);
    agreeOnPhase(comm, [&] {
      injectFault(comm, "render");
      renderer->render(camera, params, partial, report.timer);
    });
    injectFault(comm, "composite");  // outside any agreement: the others are already exchanging
    compositor->composite(comm, partial, decomposition->visibilityOrder(camera, block.global), options, result,
                          report.timer);
    report.timer.count("bytes_sent", comm.bytesSent() - sentBefore);
    report.timer.count("bytes_received", comm.bytesReceived() - receivedBefore);
    report.timer.count("messages_sent", comm.messagesSent() - messagesBefore);
    agreeOnPhase(comm, [&] {
      if (comm.rank() == 0 && !scene.out.empty()) {
        auto scope = report.timer.measure(stage::write);
        writePng(result, frameOutputPath(scene.out, frame, scene.frames), glm::vec3(scene.background));
      }
    });
    nlohmann::json mine =
        frameRecord(scene, block.global, block.data.type(), renderer->name(), frame, comm.size(), report.timer);
    if (!renderer->deviceName().empty()) mine["device"] = renderer->deviceName();
    mine["compositor"] = compositorName;
    mine["compress"] = scene.compress;
    if (!autoChoice.is_null()) mine["compositor_auto"] = autoChoice;
    mine["blend_engine"] = blendEngine->name();
    report.record = reduceRecords(comm, mine);
    if (comm.rank() == 0) {
      lines += report.record.dump() + "\n";
      if (progress && scene.frames > 1) {
        std::ostringstream line;
        line << "vl3: frame " << frame + 1 << "/" << scene.frames << " on " << comm.size() << " ranks in " << std::fixed
             << std::setprecision(3) << report.record["total_seconds"].get<double>() << " s";
        progress(line.str());
      }
    }
    reports.push_back(std::move(report));
  }
  agreeOnPhase(comm, [&] {
    if (comm.rank() == 0 && !scene.timings.empty()) writeTextAtomically(scene.timings, lines);
  });
  return reports;
}

}  // namespace vl3
