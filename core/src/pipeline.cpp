// Single-process pipeline: load, partition, upload, render every block, blend in
// visibility order, write. It produces the per-frame timing records the model reads.
#include "vl3/pipeline.hpp"

#include <algorithm>
#include <cstdio>
#include <iomanip>
#include <sstream>

#include "vl3/effects.hpp"
#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {

BlockRenderer::BlockRenderer(const Registries& registries, const std::string& backend, const Volume& volume, int blocks,
                             StageTimer& timer, const BackendOptions& options, int ghost)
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

Image BlockRenderer::render(const Camera& camera, const RenderParams& params, int width, int height,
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

std::string frameOutputPath(const std::string& out, int frame, int frames) {
  if (frames <= 1) return out;
  const auto dot = out.rfind('.');
  const auto slash = out.rfind('/');
  const bool hasExt = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  char number[16];
  std::snprintf(number, sizeof number, "_%04d", frame);
  return hasExt ? out.substr(0, dot) + number + out.substr(dot) : out + number;
}

namespace {

void checkScene(const Scene& scene) {
  checkImageSize(scene.width, scene.height, "--size");
  if (!(scene.step > 0.0) || !std::isfinite(scene.step)) fail("--step", "sample spacing must be a positive number");
  if (scene.frames < 1) fail("--frames", "frame count must be at least 1");
  if (scene.blocks < 1) fail("--blocks", "block count must be at least 1");
  if (!(scene.earlyTermination > 0.0)) fail("--early-termination", "threshold must be positive");
  if (scene.threads < 0) fail("--threads", "thread count must be 0 (all cores) or more");
}

}  // namespace

nlohmann::json frameRecord(const Scene& scene, const Geometry& geometry, VoxelType type, const std::string& backend,
                           int frame, int ranks, const StageTimer& timer) {
  nlohmann::json record;
  record["frame"] = frame;
  record["backend"] = backend;
  record["ranks"] = ranks;
  record["blocks"] = ranks > 1 ? ranks : scene.blocks;
  record["image"] = {scene.width, scene.height};
  record["volume"] = {geometry.dims.x, geometry.dims.y, geometry.dims.z};
  record["voxel_type"] = voxelTypeName(type);
  record["voxel_bytes"] = voxelSize(type);
  record["step"] = scene.step;
  record["interpolation"] = interpolationName(scene.interpolation);
  record["effects"] = scene.effects.variantName();
  record["stages"] = timer.stagesJson();
  record["counters"] = timer.counters();
  record["total_seconds"] = timer.total();
  return record;
}

std::vector<FrameReport> runScene(const Registries& registries, const Scene& scene,
                                  const std::function<void(const std::string&)>& progress) {
  checkScene(scene);
  StageTimer setup;
  Volume volume;
  measureLoad(setup, [&] {
    volume = loadVolume(registries, scene.input, scene.load);
    if (scene.densify) volume = densify(volume);
  });
  setup.count("volume_bytes", static_cast<double>(volume.storageBytes()));
  const ValueRange range = computeRange(volume);
  const TransferFunction tf = sceneTransferFunction(scene, range);
  BlockRenderer renderer(registries, scene.backend, volume, scene.blocks, setup, scene.device,
                         scene.effects.ghostVoxels(scene.step));
  const RenderParams params = renderParams(scene, tf);
  const double aspect = static_cast<double>(scene.width) / scene.height;

  std::vector<FrameReport> reports;
  std::string lines;
  for (int frame = 0; frame < scene.frames; ++frame) {
    FrameReport report;
    report.frame = frame;
    if (frame == 0) report.timer.merge(setup);
    const Camera camera = frameCamera(scene.camera, volume.geometry(), aspect, frame, scene.frames);
    const Image image = renderer.render(camera, params, scene.width, scene.height, report.timer);
    if (!scene.out.empty()) {
      auto scope = report.timer.measure(stage::write);
      writePng(image, frameOutputPath(scene.out, frame, scene.frames), glm::vec3(scene.background));
    }
    report.record =
        frameRecord(scene, volume.geometry(), volume.type(), renderer.backendName(), frame, 1, report.timer);
    if (!renderer.deviceName().empty()) report.record["device"] = renderer.deviceName();
    lines += report.record.dump() + "\n";
    if (progress && scene.frames > 1) {
      std::ostringstream line;
      line << "vl3: frame " << frame + 1 << "/" << scene.frames << " rendered in " << std::fixed << std::setprecision(3)
           << report.timer.seconds(stage::render) << " s";
      progress(line.str());
    }
    reports.push_back(std::move(report));
  }
  if (!scene.timings.empty()) writeTextAtomically(scene.timings, lines);
  return reports;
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
