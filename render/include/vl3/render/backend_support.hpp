// What every backend shares around its kernel: which device a rank takes, the check of
// the render parameters, device counters, and the footprint its rays are cast in.
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>

#include "vl3/renderer.hpp"

namespace vl3 {

// This process's rank among the ranks on its node, from the launcher's environment
// (Open MPI, MPICH, MVAPICH2, Slurm), or 0: device backends spread ranks over a node's
// devices with it (one rank per device, as the paper runs).
int localRankOnNode();

// This host's physical memory in bytes, or 0 when the system cannot say: where the blocks of a
// backend that keeps them in host memory (tbb, llvmpipe's textures) must fit.
std::uint64_t hostMemoryBytes();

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
