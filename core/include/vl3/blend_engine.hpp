// Blend engines: how a compositor blends the pieces of one image region in visibility
// order, on the CPU with core's over or on a GPU (the glsl backend's GL engine).
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "vl3/image.hpp"
#include "vl3/timing.hpp"

namespace vl3 {

// A run of pixels that a blend reads; compositors point these at their own partial
// image or at received messages, so blending copies no input.
struct PixelSpan {
  const Rgba* data = nullptr;
  std::size_t count = 0;
};

class BlendEngine {
 public:
  virtual ~BlendEngine() = default;
  virtual std::string name() const = 0;
  // pieces[0] is nearest the camera; each is `width` pixels wide, all of one length.
  // Writes their composite to `out` (that length too), which may be pieces[0].data.
  // Records the paper's compositing terms: composite-upload, blend, composite-readback.
  virtual void blendInOrder(const std::vector<PixelSpan>& pieces, int width, Rgba* out, StageTimer& timer) = 0;
};

// Core's over on the CPU (stage blend only): the default.
class CpuBlendEngine final : public BlendEngine {
 public:
  std::string name() const override { return "cpu"; }
  void blendInOrder(const std::vector<PixelSpan>& pieces, int width, Rgba* out, StageTimer& timer) override;
};

}  // namespace vl3
