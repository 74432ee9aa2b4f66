// The Renderer interface every backend implements (DESIGN section 3): it takes
// one block, then renders partial images of it for any camera.
#pragma once
#include <cstdint>
#include <span>
#include <string>

#include "vl3/camera.hpp"
#include "vl3/decomposition.hpp"
#include "vl3/image.hpp"
#include "vl3/timing.hpp"
#include "vl3/transfer_function.hpp"

namespace vl3 {

struct Effects;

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

struct Capabilities {
  bool earlyTermination = false;
  bool emptySpaceSkipping = false;
  std::string precision;  // "float64", "float32"
  bool filteredInterpolation = false;
  bool effects = false;  // renders RenderParams::effects (shading, MIP, clipping, ...)
};

// Which device a device backend runs on: an index or a name substring, empty for
// automatic; and which GL context provider the glsl backend uses.
struct BackendOptions {
  std::string clPlatform;
  std::string clDevice;
  std::string glContext = "auto";  // osmesa, egl or auto
};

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

// This process's rank among the ranks on its node, from the launcher's environment
// (Open MPI, MPICH, MVAPICH2, Slurm), or 0: device backends spread ranks over a node's
// devices with it (one rank per device, as the paper runs).
int localRankOnNode();

// Device backends count per ray into `slots` slots for each of samples, early-terminated
// rays, skipped macro-cells and skipped constant tiles, in that order (fewer atomic
// collisions); sums them into the timer's counters, with `tiles` (a sparse field whose cells
// mark its tiles, MacroCells::marksTiles) tiles_skipped and leaves_skipped as well.
void countDeviceCounters(StageTimer& timer, std::span<const std::uint32_t> counts, std::size_t slots, bool tiles);

// Throws vl3::Error when the renderer cannot honour params for its data (say, filtered
// interpolation, which no backend has for sparse data).
void requireSupported(const Renderer& renderer, const RenderParams& params, bool sparseData);

// The pixels whose rays can take a sample in the block (its owned box's footprint, see
// RayGenerator::footprint): backends cast rays there only and clear the other pixels.
PixelRect blockFootprint(const Block& block, const Camera& camera, int width, int height);

}  // namespace vl3
