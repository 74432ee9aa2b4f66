// The Renderer interface every backend implements (DESIGN section 3): it takes
// one block, then renders partial images of it for any camera.
#pragma once
#include <string>

#include "vl3/camera.hpp"
#include "vl3/decomposition.hpp"
#include "vl3/image.hpp"
#include "vl3/timing.hpp"
#include "vl3/transfer_function.hpp"

namespace vl3 {

struct RenderParams {
  const TransferFunction* transferFunction = nullptr;
  double stepVoxels = 1.0;          // sample spacing, in voxels of the smallest spacing
  double earlyTermination = 0.999;  // stop a ray once its alpha reaches this (>= 1: never)
  int threads = 0;                  // CPU threads a parallel backend may use (0: all cores)
};

struct Capabilities {
  bool earlyTermination = false;
  bool emptySpaceSkipping = false;
  std::string precision;  // "float64", "float32"
};

class Renderer {
 public:
  virtual ~Renderer() = default;
  virtual std::string name() const = 0;
  virtual Capabilities capabilities() const = 0;
  // Stage "upload": takes the block (and builds any acceleration structure).
  virtual void setVolume(const Block& block, StageTimer& timer) = 0;
  // Stages "render" and "readback": fills image (premultiplied RGBA) with this block's
  // contribution along every pixel's ray. Counters: samples, rays, ...
  virtual void render(const Camera& camera, const RenderParams& params, Image& image, StageTimer& timer) = 0;
};

}  // namespace vl3
