// The compositing suites' scene and in-process runs (compositing_fixtures.hpp).
#include "compositing_fixtures.hpp"

#include <algorithm>
#include <memory>
#include <mutex>

#include "vl3/comm/in_process.hpp"
#include "vl3/loaders/synthetic.hpp"

namespace vl3::test {

const Volume& compositingVolume() {
  static const Volume volume = [] {
    Volume v = makeSyntheticVolume("marschner-lobb", {37, 31, 29}, VoxelType::Float32);
    v.geometry().spacing = {1.0, 1.1, 0.9};
    return v;
  }();
  return volume;
}

const TransferFunction& compositingTf() {
  static const TransferFunction tf({{0.0, {0.1, 0.2, 0.9}}, {1.0, {0.9, 0.3, 0.1}}}, {{0.0, 0.0}, {1.0, 0.6}},
                                   std::nullopt);
  return tf;
}

std::vector<NamedCamera> compositingCameras() {
  std::vector<NamedCamera> chosen;
  for (const auto& c : standardCameras(compositingVolume().geometry()))
    if (c.name != "grazing_top_face") chosen.push_back(c);
  return chosen;
}

Image singleRankRender(const Camera& camera) {
  return renderVolume(fastestBackend(), compositingVolume(), camera, compositingTf(), kCompositingSide,
                      kCompositingSide, 0.7, 1, 1.0);
}

Partials renderPartials(int ranks, const Camera& camera) {
  const Decomposition decomposition(compositingVolume().dims(), ranks);
  Partials partials;
  partials.order = decomposition.visibilityOrder(camera, compositingVolume().geometry());
  for (int id = 0; id < ranks; ++id) {
    StageTimer timer;
    auto renderer = builtinRegistries().backends.create(fastestBackend(), "backend");
    renderer->setVolume(extractBlock(compositingVolume(), decomposition, id), timer);
    Image image(kCompositingSide, kCompositingSide);
    renderer->render(camera, RenderParams{&compositingTf(), 0.7, 1.0}, image, timer);
    partials.images.push_back(std::move(image));
  }
  return partials;
}

namespace {

// Rank `comm.rank()`'s partial as a compositor gets it: as rendered, or copied into memory the
// ranks share, with the options saying where every rank's lies.
struct RankPartial {
  std::unique_ptr<SharedPartials> shared;
  const Image* image = nullptr;
  CompositeOptions options;
};
RankPartial rankPartial(Communicator& comm, const Partials& partials, const CompositeOptions& options, bool inPlace) {
  RankPartial mine{nullptr, &partials.images[static_cast<std::size_t>(comm.rank())], options};
  if (!inPlace) return mine;
  std::string whyNot;
  mine.shared = SharedPartials::make(comm, mine.image->width(), mine.image->height(), whyNot);
  if (!mine.shared) throw Error("in-process ranks shared no memory: " + whyNot);
  Image& shared = mine.shared->partial();
  std::copy(mine.image->pixels().begin(), mine.image->pixels().end(), shared.pixels().begin());
  shared.setActive(mine.image->active());
  mine.image = &shared;
  mine.options.inPlace = mine.shared->inPlace();
  return mine;
}

Outcome composited(const std::string& name, const Partials& partials, const CompositeOptions& options,
                   const ComponentSettings& settings, bool inPlace) {
  const std::size_t ranks = partials.images.size();
  const int width = partials.images.at(0).width(), height = partials.images[0].height();
  Outcome outcome;
  outcome.image = Image(width, height);
  outcome.bytesSentByRank.resize(ranks);
  outcome.bytesReceivedByRank.resize(ranks);
  std::mutex mutex;
  runInProcess(static_cast<int>(partials.images.size()), [&](Communicator& comm) {
    auto compositor = builtinRegistries().compositors.create(name, "compositor", settings);
    const RankPartial mine = rankPartial(comm, partials, options, inPlace);
    StageTimer timer;
    Image result(width, height);
    compositor->composite(comm, *mine.image, partials.order, mine.options, result, timer);
    std::lock_guard lock(mutex);
    outcome.bytesSent += comm.bytesSent();
    outcome.bytesSentByRank[static_cast<std::size_t>(comm.rank())] = comm.bytesSent();
    outcome.bytesReceivedByRank[static_cast<std::size_t>(comm.rank())] = comm.bytesReceived();
    outcome.messagesSent += comm.messagesSent();
    for (const auto& [counter, value] : timer.counters()) outcome.counters[counter] += value;
    if (comm.rank() != 0) return;
    outcome.image = std::move(result);
    outcome.rootCounters = timer.counters();
  });
  return outcome;
}

}  // namespace

Outcome compositeInProcess(const std::string& name, const Partials& partials, const CompositeOptions& options,
                           const ComponentSettings& settings) {
  return composited(name, partials, options, settings, false);
}

Outcome compositeInPlace(const std::string& name, const Partials& partials, const CompositeOptions& options) {
  return composited(name, partials, options, {}, true);
}

std::vector<ImageShare> sharesInProcess(const std::string& name, const Partials& partials, bool inPlace) {
  std::vector<ImageShare> shares(partials.images.size());
  runInProcess(static_cast<int>(partials.images.size()), [&](Communicator& comm) {
    auto compositor = builtinRegistries().compositors.create(name, "compositor", {});
    const RankPartial mine = rankPartial(comm, partials, {}, inPlace);
    StageTimer timer;
    compositor->compositeShare(comm, *mine.image, partials.order, mine.options,
                               shares[static_cast<std::size_t>(comm.rank())], timer);
  });
  return shares;
}

std::vector<std::string> compiledCompositors() {
  std::vector<std::string> names;
  for (const auto* entry : builtinRegistries().compositors.entries())
    if (entry->compiled) names.push_back(entry->name);
  return names;
}

}  // namespace vl3::test
