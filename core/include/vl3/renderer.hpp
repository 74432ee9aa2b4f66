// The Renderer interface every backend implements (docs/architecture.md): it takes
// one block, then renders partial images of it for any camera.
#pragma once
#include <string>

#include "vl3/camera.hpp"
#include "vl3/component_settings.hpp"
#include "vl3/decomposition.hpp"
#include "vl3/image.hpp"
#include "vl3/timing.hpp"

namespace vl3 {

struct Effects;
class TransferFunction;

// How samples are interpolated: exact trilinear arithmetic on the voxels, the device's
// own filtered texture sampling (faster on GPUs, lower precision), or the nearest
// lattice point's value (trilinear at the rounded position: one voxel, no blending).
enum class Interpolation { Exact, Filtered, Nearest };
const char* interpolationName(Interpolation interpolation);
// Parses "exact", "filtered" or "nearest"; throws vl3::Error naming `where`.
Interpolation parseInterpolation(const std::string& text, const std::string& where);

struct RenderParams {
  const TransferFunction* transferFunction = nullptr;
  double stepVoxels = 1.0;          // sample spacing, in voxels of the smallest spacing
  double earlyTermination = 0.999;  // stop a ray once its alpha reaches this (>= 1: never)
  int threads = 0;                  // CPU threads a parallel backend may use (0: all cores)
  Interpolation interpolation = Interpolation::Exact;
  const Effects* effects = nullptr;  // null or none on: plain emission-absorption
};

// What a backend can honour beyond plain exact sampling; requireSupported refuses the rest.
struct Capabilities {
  bool filteredInterpolation = false;
  bool effects = false;      // renders RenderParams::effects (shading, MIP, clipping, ...)
  bool threadCount = false;  // honours RenderParams::threads (--threads): a rank's share of the cores
  bool serial = false;       // renders on one core by design: the model gives it one lane
};

// What a backend (or blend engine) is made with: the settings components declare for themselves
// (--cl-device, --gl-context, ...), by key.
using BackendOptions = ComponentSettings;

class Renderer {
 public:
  virtual ~Renderer() = default;
  virtual std::string name() const = 0;
  virtual Capabilities capabilities() const = 0;
  // The device the backend runs on, in words ("" for the host CPU).
  virtual std::string deviceName() const { return ""; }
  // Stage "upload": takes the block (and builds any acceleration structure).
  virtual void setVolume(const Block& block, StageTimer& timer) = 0;
  // Stages "render" and "readback": fills image (premultiplied RGBA) with this block's
  // contribution along every pixel's ray. Counters: samples, rays, ...
  virtual void render(const Camera& camera, const RenderParams& params, Image& image, StageTimer& timer) = 0;
};

}  // namespace vl3
