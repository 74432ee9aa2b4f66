// The single-process pipeline: load, partition into blocks, upload, render each
// block, blend in visibility order, write; every stage timed per frame.
#pragma once
#include <functional>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "vl3/registry.hpp"
#include "vl3/scene.hpp"

namespace vl3 {

// Renders `volume` split into `blocks` blocks, each by its own renderer instance of
// `backend`, blended front to back into one image. Stages accumulate into timer.
class BlockRenderer {
 public:
  BlockRenderer(const Registries& registries, const std::string& backend, const Volume& volume, int blocks,
                StageTimer& timer, const BackendOptions& options = {}, int ghost = 1);
  Image render(const Camera& camera, const RenderParams& params, int width, int height, StageTimer& timer);
  const std::string& backendName() const { return backendName_; }
  // Partial images are rounded to this precision before they are blended (default float32).
  void setPartialPrecision(PartialPrecision precision) { partialPrecision_ = precision; }
  std::string deviceName() const { return renderers_.front()->deviceName(); }

 private:
  Geometry geometry_;
  bool sparse_ = false;
  Decomposition decomposition_;
  std::vector<std::unique_ptr<Renderer>> renderers_;
  std::string backendName_;
  PartialPrecision partialPrecision_ = PartialPrecision::Float32;
};

struct FrameReport {
  int frame = 0;
  StageTimer timer;
  nlohmann::json record;  // one JSON line of the timings file
};

// One frame's JSON record: what was rendered, per-stage seconds and counters.
nlohmann::json frameRecord(const Scene& scene, const Geometry& geometry, VoxelType type, const std::string& backend,
                           int frame, int ranks, const StageTimer& timer);

// Runs a whole scene (all frames); `progress` gets one line per frame.
std::vector<FrameReport> runScene(const Registries& registries, const Scene& scene,
                                  const std::function<void(const std::string&)>& progress);

// The output name of frame i: the path itself for one frame, else name_0000.png.
std::string frameOutputPath(const std::string& out, int frame, int frames);

// Table of per-stage median/min/max over frames, and counters.
std::string formatTimingTable(const std::vector<FrameReport>& reports);

}  // namespace vl3
