// The single-process driver of the frame loop: load, partition into blocks, upload, render
// each block, blend in visibility order; every stage timed per frame.
#pragma once
#include <functional>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "vl3/pipeline/frame_loop.hpp"
#include "vl3/pipeline/scene.hpp"
#include "vl3/registry.hpp"

namespace vl3 {

// The blocks of one volume rendered in this process: `volume` split into `blocks` blocks, each
// by its own renderer instance of `backend`, blended front to back into one image. Stages
// accumulate into timer.
class InProcessBlocks {
 public:
  InProcessBlocks(const Registries& registries, const std::string& backend, const Volume& volume, int blocks,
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

// The frame loop's driver in one process: loads the scene's volume and renders it as
// `scene.blocks` blocks.
std::unique_ptr<FrameDriver> makeLocalDriver(const Registries& registries, const Scene& scene);

// Runs a whole scene (all frames) in this process; `progress` gets one line per frame.
std::vector<FrameReport> runScene(const Registries& registries, const Scene& scene,
                                  const std::function<void(const std::string&)>& progress);

// Table of per-stage median/min/max over frames, and counters.
std::string formatTimingTable(const std::vector<FrameReport>& reports);

}  // namespace vl3
