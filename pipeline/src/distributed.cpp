// Distributed pipeline. Failures that a rank can report (bad file, no memory, no
// backend) are agreed on at phase boundaries, so every rank exits cleanly and rank 0
// prints the failing rank's message; the rest is timed like the single-rank pipeline.
#include "vl3/pipeline/distributed.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <limits>
#include <memory>
#include <new>
#include <sstream>

#include "vl3/io.hpp"
#include "vl3/render/backend_support.hpp"
#include "vl3/sparse_field.hpp"
#include "vl3/wire.hpp"

namespace vl3 {
namespace {

constexpr int kScatterTag = 20;

// Testing aid: VL3_FAULT_RANK=r makes rank r fail in phase VL3_FAULT_PHASE (load, render
// or composite; default load), the way an unreadable file or a lost device would; after
// VL3_FAULT_AFTER times through the phase (default 0), as a device lost mid-run would.
void injectFault(const Communicator& comm, const char* phase) {
  const char* rank = std::getenv("VL3_FAULT_RANK");
  if (!rank || std::atoi(rank) != comm.rank()) return;
  const char* wanted = std::getenv("VL3_FAULT_PHASE");
  if (std::string(wanted ? wanted : "load") != phase) return;
  static int passes = 0;
  const char* after = std::getenv("VL3_FAULT_AFTER");
  if (passes++ < (after ? std::atoi(after) : 0)) return;
  throw Error(std::string("injected fault in phase ") + phase + " (VL3_FAULT_RANK)");
}

// Every rank must have parsed the same scene; the output paths may differ.
void checkSameScene(Communicator& comm, const Scene& scene) {
  nlohmann::json mine = sceneToJson(scene);
  mine.erase("out");  // only rank 0 writes them
  mine.erase("timings");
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

namespace {

// Every rank's counts summed, so each rank holds the histogram of the whole volume.
Histogram globalHistogram(Communicator& comm, const Volume& data, const ValueRange& range, int bins) {
  Histogram histogram = computeHistogram(data, range, bins);
  Message message(histogram.counts.size() * sizeof(std::int64_t));
  std::memcpy(message.data(), histogram.counts.data(), message.size());
  std::fill(histogram.counts.begin(), histogram.counts.end(), 0);
  for (const auto& part : comm.allGather(message)) {
    std::vector<std::int64_t> theirs(histogram.counts.size());
    std::memcpy(theirs.data(), part.data(), std::min(part.size(), message.size()));
    for (std::size_t i = 0; i < theirs.size(); ++i) histogram.counts[i] += theirs[i];
  }
  return histogram;
}

// --wire: as named, or (auto) the smallest format whose error bound, for the encodings a pixel
// goes through in this compositor's exchange of `ranks` ranks, fits the accuracy budget.
WireFormat chooseWire(const Registries& registries, const std::string& setting, const std::string& compositor,
                      int ranks, nlohmann::json& why) {
  if (setting != "auto") return *wireFormatNamed(setting);
  const ExchangeShape* shape = findExchange(registries.exchanges, compositor);
  const WireFormat chosen = autoWire(shape, ranks);
  if (!shape) {
    why = {{"chosen", wireFormatName(chosen)},
           {"because", "compositor '" + compositor + "' declares no exchange shape"}};
    return chosen;
  }
  const WireEncodings encodings = wireEncodings(*shape, ranks, true);
  why = {{"chosen", wireFormatName(chosen)},
         {"stages", encodings.stages},
         {"edges", encodings.edges},
         {"budget", kWireErrorBudget},
         {"bounds",
          {{"rgba8", wireErrorBound(WireFormat::Byte, encodings)},
           {"half", wireErrorBound(WireFormat::Half, encodings)}}}};
  return chosen;
}

// One rank of the sort-last pipeline: this rank's block, its renderer, and the compositor
// that blends every rank's partial image into rank 0's.
class RankDriver final : public FrameDriver {
 public:
  RankDriver(const Registries& registries, const Scene& scene, Communicator& comm, const CompositorChooser& choose)
      : scene_(scene), comm_(comm) {
    checkSameScene(comm, scene);
    requireEffectsFeasible(scene.effects, comm.size(), "ranks");
    measureLoad(setup_, [&] {
      block_ = loadMyBlock(registries, scene, comm, decomposition_);
      if (scene.densify) block_.data = densify(block_.data);
    });
    setup_.count("volume_bytes", static_cast<double>(block_.data.storageBytes()));
    range_ = globalRange(comm, block_.data);
    agreeOnPhase(comm, [&] {
      renderer_ = registries.backends.create(scene.backend, "backend", scene.device);
      const CompositingChoice choice =
          choose ? choose(block_.global, comm.size()) : CompositingChoice{scene.compositor, nullptr, 0};
      const auto& entry = registries.compositors.resolve(choice.compositor, "compositor");
      autoChoice_ = choice.why;
      if (choice.linkBytesPerSecond > 0) {
        linkBytesPerSecond_ = choice.linkBytesPerSecond;
        linkFrom_ = scene.calibration;
      }
      compositorName_ = entry.name;
      compositor_ = entry.factory(scene.device);
      compositor_->check(comm.size(), compositeOptions());
      wire_ = chooseWire(registries, scene.wire, compositorName_, comm.size(), wireChoice_);
      blendEngine_ = registries.blenders.create(scene.blendEngine, "blend engine", scene.device);
      renderer_->setVolume(block_, setup_);
    });
  }

  const Geometry& global() const override { return block_.global; }
  VoxelType voxelType() const override { return block_.data.type(); }
  const ValueRange& range() const override { return range_; }
  std::string backendName() const override { return renderer_->name(); }
  std::string deviceName() const override { return renderer_->deviceName(); }
  int ranks() const override { return comm_.size(); }
  bool isRankZero() const override { return comm_.rank() == 0; }
  Histogram histogram(int bins) override { return globalHistogram(comm_, block_.data, range_, bins); }

  void render(const FrameRequest& request, Frame& frame) override {
    const double sentBefore = comm_.bytesSent(), receivedBefore = comm_.bytesReceived(),
                 messagesBefore = comm_.messagesSent();
    // The renderer's buffer is kept across frames: its pages stay faulted in.
    if (!partial_ || partial_->width() != request.width || partial_->height() != request.height)
      sizeBuffers(request.width, request.height);
    Image& partial = *partial_;
    Image result;
    agreeOnPhase(comm_, [&] {
      injectFault(comm_, "render");
      requireSupported(*renderer_, request.params, block_.data.sparse() != nullptr);
      renderer_->render(request.camera, request.params, partial, frame.timer);
      if (inPlace_.on() && partial.pixels().data() != inPlace_.partials[static_cast<std::size_t>(comm_.rank())])
        throw Error("backend '" + renderer_->name() + "' moved its image out of the memory the ranks share");
    });
    injectFault(comm_, "composite");  // outside any agreement: the others are already exchanging
    const CompositeOptions options = compositeOptions();
    const auto order = decomposition_->visibilityOrder(request.camera, block_.global);
    ImageShare share;
    if (request.encodeShare)
      compositor_->compositeShare(comm_, partial, order, options, share, frame.timer);
    else
      compositor_->composite(comm_, partial, order, options, result, frame.timer);
    frame.timer.count("bytes_sent", comm_.bytesSent() - sentBefore);
    frame.timer.count("bytes_received", comm_.bytesReceived() - receivedBefore);
    frame.timer.count("messages_sent", comm_.messagesSent() - messagesBefore);
    if (!request.encodeShare) {
      frame.image = std::move(result);
      return;
    }
    std::vector<EncodedPiece> mine;
    agreeOnPhase(comm_, [&] { mine = encodeShare(share, request.encodeShare, frame.timer); });
    frame.pieces = gatherPieces(comm_, std::move(mine), frame.timer);
  }

  void agree(const std::function<void()>& phase) override { agreeOnPhase(comm_, phase); }

  nlohmann::json finishRecord(nlohmann::json mine) override {
    mine["compositor"] = compositorName_;
    // Runs as this rank sent them last (left to the model: where they paid for its partial).
    mine["compress"] = sendsRuns(compositeOptions(), partial_ ? partial_->transparentShare() : 0.0);
    mine["compress_auto"] = !scene_.compress.has_value();
    if (!scene_.compress.has_value())
      mine["compress_weighed"] = {{"transparent_share", partial_ ? partial_->transparentShare() : 0.0},
                                  {"link_bytes_per_second", linkBytesPerSecond_},
                                  {"link_from", linkFrom_},
                                  {"runs_seconds_per_pixel", kRunsSecondsPerPixel}};
    mine["wire"] = wireFormatName(wire_);
    mine["in_place"] = inPlace_.on();
    if (!inPlace_.on()) mine["in_place_why_not"] = sharedWhyNot_;
    if (!wireChoice_.is_null()) mine["wire_auto"] = wireChoice_;
    if (!autoChoice_.is_null()) mine["compositor_auto"] = autoChoice_;
    mine["blend_engine"] = blendEngine_->name();
    return reduceRecords(comm_, mine);
  }

 private:
  CompositeOptions compositeOptions() const {
    CompositeOptions options;
    options.radixK = scene_.radixK;
    options.compress = scene_.compress.value_or(false);
    options.blendEngine = blendEngine_.get();
    options.wire = wire_;
    options.compressAuto = !scene_.compress.has_value();
    options.linkBytesPerSecond = linkBytesPerSecond_;
    options.runsSecondsPerPixel = kRunsSecondsPerPixel;
    options.inPlace = inPlace_;
    return options;
  }

  // The renderer's buffer for frames of this size: in memory the ranks share when they can,
  // else its own. Every rank calls it together: shared memory comes and goes collectively.
  void sizeBuffers(int width, int height) {
    ownPartial_.reset();
    if (shared_) shared_->release();
    shared_.reset();
    if (scene_.sharedMemory == "off")
      sharedWhyNot_ = "--shared-memory off";
    else if (comm_.size() == 1)
      sharedWhyNot_ = "one rank";
    else
      shared_ = SharedPartials::make(comm_, width, height, sharedWhyNot_);
    partial_ = shared_ ? &shared_->partial() : (ownPartial_ = std::make_unique<Image>(width, height)).get();
    inPlace_ = shared_ ? shared_->inPlace() : InPlace{};
  }

  const Scene& scene_;
  Communicator& comm_;
  std::unique_ptr<Decomposition> decomposition_;
  Block block_;
  ValueRange range_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<Compositor> compositor_;
  std::unique_ptr<BlendEngine> blendEngine_;
  std::string compositorName_;
  nlohmann::json autoChoice_;  // why --compositor auto chose what it did
  // What runs left to the model save per byte: the calibration's link, else this project's.
  double linkBytesPerSecond_ = kDefaultLinkBytesPerSecond;
  std::string linkFrom_ = "default";
  WireFormat wire_ = WireFormat::Float32;
  nlohmann::json wireChoice_;  // why --wire auto chose what it did
  // The renderer's buffer, kept across frames: in memory the ranks share, or its own.
  std::unique_ptr<SharedPartials> shared_;
  std::unique_ptr<Image> ownPartial_;
  Image* partial_ = nullptr;
  InPlace inPlace_;
  std::string sharedWhyNot_;
};

}  // namespace

std::unique_ptr<FrameDriver> makeRankDriver(const Registries& registries, const Scene& scene, Communicator& comm,
                                            const CompositorChooser& choose) {
  return std::make_unique<RankDriver>(registries, scene, comm, choose);
}

std::vector<FrameReport> runDistributedScene(const Registries& registries, const Scene& scene, Communicator& comm,
                                             const std::function<void(const std::string&)>& progress,
                                             const CompositorChooser& choose) {
  agreeOnPhase(comm, [&] { validateScene(scene); });
  const auto driver = makeRankDriver(registries, scene, comm, choose);
  return runFrames(*driver, scene, progress);
}

}  // namespace vl3
