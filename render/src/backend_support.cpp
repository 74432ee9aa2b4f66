// What every backend shares around its kernel: the device for this rank, the check that it
// can honour the render parameters (an unsupported mode is an error, never ignored), the
// device counters' reduction and the pixels a block can cover.
#include "vl3/render/backend_support.hpp"

#include <unistd.h>

#include <cstdlib>

#include "vl3/error.hpp"
#include "vl3/render/effects.hpp"
#include "vl3/render/sampling.hpp"

namespace vl3 {

std::uint64_t hostMemoryBytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), pageSize = ::sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || pageSize <= 0) return 0;
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(pageSize);
}

int localRankOnNode() {
  for (const char* name :
       {"OMPI_COMM_WORLD_LOCAL_RANK", "MPI_LOCALRANKID", "MV2_COMM_WORLD_LOCAL_RANK", "SLURM_LOCALID"}) {
    const char* text = std::getenv(name);
    if (!text || !*text) continue;
    char* end = nullptr;
    const long value = std::strtol(text, &end, 10);
    if (*end == '\0' && value >= 0 && value < (1 << 20)) return static_cast<int>(value);
  }
  return 0;
}

void requireSupported(const Renderer& renderer, const RenderParams& params, bool sparseData) {
  if (params.interpolation == Interpolation::Filtered && sparseData)
    fail("--interpolation",
         "sparse and AMR volumes are sampled exactly (trilinear through page tables); use --interpolation exact");
  if (params.interpolation == Interpolation::Filtered && !renderer.capabilities().filteredInterpolation)
    fail("--interpolation", "backend '" + renderer.name() +
                                "' has no filtered (texture) sampling; use --interpolation exact or a device "
                                "backend (opencl)");
  if (activeEffects(params) && !renderer.capabilities().effects)
    fail("effects", "backend '" + renderer.name() + "' does not render effects (" + params.effects->variantName() +
                        "); use another backend, or a scene without 'effects'");
}

void countDeviceCounters(StageTimer& timer, std::span<const std::uint32_t> counts, std::size_t slots, bool tiles) {
  double samples = 0.0, terminated = 0.0, skipped = 0.0, tilesSkipped = 0.0;
  for (std::size_t slot = 0; slot < slots; ++slot) {
    samples += counts[slot];
    terminated += counts[slots + slot];
    skipped += counts[2 * slots + slot];
    tilesSkipped += counts[3 * slots + slot];
  }
  timer.count("samples", samples);
  timer.count("rays_terminated_early", terminated);
  timer.count("macrocells_skipped", skipped);
  if (tiles) {
    timer.count("tiles_skipped", tilesSkipped);
    timer.count("leaves_skipped", skipped - tilesSkipped);
  }
}

PixelRect blockFootprint(const Block& block, const Camera& camera, int width, int height) {
  const OwnedBox box = block.extent.ownedBox();
  const Geometry& global = block.global;
  return RayGenerator(camera, width, height)
      .footprint(global.origin + box.lo * global.spacing, global.origin + box.hi * global.spacing);
}

}  // namespace vl3
