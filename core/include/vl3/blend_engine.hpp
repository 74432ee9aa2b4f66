// Blend engines: how a compositor blends the pieces of one image region in visibility
// order, on the CPU with core's over or on a GPU (the glsl backend's GL engine).
#pragma once
#include <string>
#include <vector>

#include "vl3/image.hpp"
#include "vl3/timing.hpp"

namespace vl3 {

class BlendEngine {
 public:
  virtual ~BlendEngine() = default;
  virtual std::string name() const = 0;
  // pieces[0] is nearest the camera; each is `width` pixels wide, all of one length.
  // Records the paper's compositing terms: composite-upload, blend, composite-readback.
  virtual std::vector<Rgba> blendInOrder(const std::vector<std::vector<Rgba>>& pieces, int width,
                                         StageTimer& timer) = 0;
};

// Core's over on the CPU (stage blend only): the default.
class CpuBlendEngine final : public BlendEngine {
 public:
  std::string name() const override { return "cpu"; }
  std::vector<Rgba> blendInOrder(const std::vector<std::vector<Rgba>>& pieces, int width, StageTimer& timer) override;
};

}  // namespace vl3
