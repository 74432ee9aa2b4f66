// The single-process driver: load, partition, upload, render every block, blend in
// visibility order. Its frames' records are the ones the model reads.
#include "vl3/pipeline/pipeline.hpp"

#include <algorithm>
#include <cstdio>
#include <iomanip>
#include <sstream>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/render/backend_support.hpp"
#include "vl3/render/effects.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {

InProcessBlocks::InProcessBlocks(const Registries& registries, const std::string& backend, const Volume& volume,
                                 int blocks, StageTimer& timer, const BackendOptions& options, int ghost)
    : geometry_(volume.geometry()), sparse_(volume.sparse() != nullptr), decomposition_([&] {
        auto scope = timer.measure(stage::partition);
        return Decomposition(volume.dims(), blocks, ghost);
      }()) {
  const auto& entry = registries.backends.resolve(backend, "backend");
  backendName_ = entry.name;
  for (const auto& extent : decomposition_.blocks()) {
    Block block = [&] {
      auto scope = timer.measure(stage::partition);
      return extractBlock(volume, decomposition_, extent.id);
    }();
    auto renderer = entry.factory(options);
    renderer->setVolume(block, timer);
    renderers_.push_back(std::move(renderer));
  }
}

Image InProcessBlocks::render(const Camera& camera, const RenderParams& params, int width, int height,
                              StageTimer& timer) {
  requireSupported(*renderers_.front(), params, sparse_);
  if (params.effects) requireEffectsFeasible(*params.effects, static_cast<int>(renderers_.size()), "--blocks");
  const auto order = decomposition_.visibilityOrder(camera, geometry_);
  Image result(width, height);
  Image partial = renderers_.size() > 1 ? Image(width, height) : Image();
  for (std::size_t i = 0; i < order.size(); ++i) {
    Renderer& renderer = *renderers_[static_cast<std::size_t>(order[i])];
    if (renderers_.size() == 1) {
      renderer.render(camera, params, result, timer);
      break;
    }
    renderer.render(camera, params, partial, timer);
    auto scope = timer.measure(stage::blend);
    roundToPrecision(partial, partialPrecision_);
    blendUnder(result, partial);
  }
  return result;
}

namespace {

class LocalDriver final : public FrameDriver {
 public:
  LocalDriver(const Registries& registries, const Scene& scene)
      : volume_(loadScene(registries, scene, setup_)),
        range_(computeRange(volume_)),
        blocks_(registries, scene.backend, volume_, scene.blocks, setup_, scene.device,
                scene.effects.ghostVoxels(scene.step)) {}

  const Geometry& global() const override { return volume_.geometry(); }
  VoxelType voxelType() const override { return volume_.type(); }
  const ValueRange& range() const override { return range_; }
  std::string backendName() const override { return blocks_.backendName(); }
  std::string deviceName() const override { return blocks_.deviceName(); }
  int ranks() const override { return 1; }
  bool isRankZero() const override { return true; }
  Histogram histogram(int bins) override { return computeHistogram(volume_, range_, bins); }

  void render(const FrameRequest& request, Frame& frame) override {
    frame.image = blocks_.render(request.camera, request.params, request.width, request.height, frame.timer);
    if (!request.encodeShare) return;
    const ImageShare share{request.width, request.height, 0, request.height, std::move(frame.image.pixels())};
    frame.image = Image();
    frame.pieces = encodeShare(share, request.encodeShare, frame.timer);
  }
  void agree(const std::function<void()>& phase) override { phase(); }
  nlohmann::json finishRecord(nlohmann::json mine) override { return mine; }

 private:
  static Volume loadScene(const Registries& registries, const Scene& scene, StageTimer& setup) {
    Volume volume;
    measureLoad(setup, [&] {
      volume = loadVolume(registries, scene.input, scene.load);
      if (scene.densify) volume = densify(volume);
    });
    setup.count("volume_bytes", static_cast<double>(volume.storageBytes()));
    return volume;
  }

  Volume volume_;
  ValueRange range_;
  InProcessBlocks blocks_;
};

}  // namespace

std::unique_ptr<FrameDriver> makeLocalDriver(const Registries& registries, const Scene& scene) {
  return std::make_unique<LocalDriver>(registries, scene);
}

std::vector<FrameReport> runScene(const Registries& registries, const Scene& scene,
                                  const std::function<void(const std::string&)>& progress) {
  validateScene(scene);
  const auto driver = makeLocalDriver(registries, scene);
  return runFrames(*driver, scene, progress);
}

std::string formatTimingTable(const std::vector<FrameReport>& reports) {
  // From the frame records, so a distributed run shows its reduced (max over ranks) stages.
  auto statistics = [&](auto get) {
    std::vector<double> values;
    for (const auto& report : reports) values.push_back(get(report.record));
    const auto [low, high] = std::minmax_element(values.begin(), values.end());
    return std::array<double, 3>{medianOf(values), *low, *high};
  };
  auto number = [](const nlohmann::json& j, const std::string& key) {
    return j.contains(key) ? j[key].get<double>() : 0.0;
  };
  std::ostringstream out;
  out << std::left << std::setw(20) << "stage" << std::right << std::setw(12) << "median s" << std::setw(12) << "min s"
      << std::setw(12) << "max s"
      << "   (" << reports.size() << " frame" << (reports.size() == 1 ? "" : "s") << ")\n";
  if (reports.empty()) return out.str();
  out << std::fixed << std::setprecision(6);
  auto row = [&](const std::string& label, const std::array<double, 3>& s) {
    out << std::left << std::setw(20) << label << std::right;
    if (s[2] == 0.0) {
      out << std::setw(12) << "-" << std::setw(12) << "-" << std::setw(12) << "-"
          << "\n";
    } else {
      out << std::setw(12) << s[0] << std::setw(12) << s[1] << std::setw(12) << s[2] << "\n";
    }
  };
  for (const auto name : kStageNames) {
    const std::string key(name);
    row(key, statistics([&](const nlohmann::json& r) { return number(r["stages"], key); }));
  }
  row("total", statistics([&](const nlohmann::json& r) { return number(r, "total_seconds"); }));
  out << std::setprecision(0);
  for (const auto& [name, value] : reports.front().record["counters"].items()) {
    const auto s = statistics([&, key = name](const nlohmann::json& r) { return number(r["counters"], key); });
    out << std::left << std::setw(20) << name << std::right << std::setw(12) << s[0] << std::setw(12) << s[1]
        << std::setw(12) << s[2] << "\n";
  }
  return out.str();
}

}  // namespace vl3
