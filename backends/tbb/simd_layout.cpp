// Run-time CPU checks, the choice of path and block layouts for the SIMD paths, compiled for
// the baseline ISA because they run before anyone knows whether AVX2 or AVX-512 exists.
#include <cstdlib>
#include <limits>
#include <string>

#include "simd_march.hpp"
#include "vl3/error.hpp"
#include "vl3/sparse_field.hpp"
#include "vl3/volume.hpp"

namespace vl3::tbb_backend {

bool cpuHasAvx2() {
#if defined(__x86_64__)
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
#else
  return false;
#endif
}

namespace {

bool cpuHasAvx512() {
#if defined(__x86_64__)
  static const bool has = cpuHasAvx2() && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                          __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq");
  return has;
#else
  return false;
#endif
}

}  // namespace

bool cpuRuns(SimdIsa isa) {
  return isa == SimdIsa::Avx512 ? cpuHasAvx512() : isa == SimdIsa::Avx2 ? cpuHasAvx2() : true;
}

const char* simdIsaName(SimdIsa isa) {
  switch (isa) {
    case SimdIsa::Avx512:
      return "avx512";
    case SimdIsa::Avx2:
      return "avx2";
    case SimdIsa::Scalar:
      break;
  }
  return "scalar";
}

SimdIsa chosenSimdIsa() {
  constexpr SimdIsa kWidestFirst[] = {SimdIsa::Avx512, SimdIsa::Avx2, SimdIsa::Scalar};
  const char* asked = std::getenv("VL3_TBB_ISA");
  for (const SimdIsa isa : kWidestFirst) {
    if (asked && *asked && asked != std::string(simdIsaName(isa))) continue;
    if (cpuRuns(isa)) return isa;
    if (asked && *asked)
      throw Error(std::string("VL3_TBB_ISA=") + asked + ", but this CPU lacks " +
                  (isa == SimdIsa::Avx512 ? "AVX-512 F, BW, VL or DQ" : "AVX2 or FMA") + " (VL3_TBB_ISA=" +
                  simdIsaName(cpuRuns(SimdIsa::Avx2) ? SimdIsa::Avx2 : SimdIsa::Scalar) + " runs here)");
  }
  throw Error(std::string("VL3_TBB_ISA='") + asked + "' is not a path of the tbb backend (avx512, avx2 or scalar)");
}

SimdLayout simdLayout(const Volume& data) {
  SimdLayout layout;
  const Index3& n = data.dims();
  const std::int64_t limit = std::numeric_limits<std::int32_t>::max() / 8;
  if (n.x < 2 || n.y < 2 || n.z < 2 || data.voxelCount() > limit) return layout;
  layout.usable = true;
  layout.strideY = static_cast<std::int32_t>(n.x);
  layout.strideZ = static_cast<std::int32_t>(n.x * n.y);
  for (int a = 0; a < 3; ++a) layout.last[a] = static_cast<std::int32_t>(n[a] - 2);
  // A 32-bit gather at voxel offset o reads bytes [o * size, o * size + 4).
  layout.lastSafeOffset =
      (static_cast<std::int64_t>(data.byteSize()) - 4) / static_cast<std::int64_t>(voxelSize(data.type()));
  return layout;
}

SparseSimdLayout sparseSimdLayout(const SparseField& field) {
  SparseSimdLayout layout;
  if (field.levels().size() != 1) return layout;  // AMR: the scalar path falls back level by level
  const SparseLevel& level = field.levels().front();
  const std::int64_t limit = std::numeric_limits<std::int32_t>::max();
  if (level.scale != glm::dvec3(1.0) || level.offset != glm::dvec3(0.0) || field.brickCount() * kBrickVoxels >= limit ||
      field.pageCount() >= limit)
    return layout;
  // The sampler adds x + 9 y + 81 z of the global base index, so each page's offset has
  // its own first point's share of that taken off.
  const std::int64_t localLimit = level.dims.x + 9 * level.dims.y + 81 * level.dims.z;
  if (localLimit >= limit / 2) return layout;
  layout.usable = true;
  layout.pageOffset.resize(field.pageBrick().size());
  const Index3& pages = level.pages;
  for (std::int64_t pz = 0, page = 0; pz < pages.z; ++pz)
    for (std::int64_t py = 0; py < pages.y; ++py)
      for (std::int64_t px = 0; px < pages.x; ++px, ++page) {
        const std::int32_t brick = field.pageBrick()[static_cast<std::size_t>(page)];
        const std::int64_t corner = 8 * (px + 9 * py + 81 * pz);
        layout.pageOffset[static_cast<std::size_t>(page)] =
            brick < 0 ? kConstantPage : static_cast<std::int32_t>(brick * kBrickVoxels - corner);
      }
  layout.pageValue = field.pageValue().data();
  layout.bricks = field.bricks().data();
  layout.pagesX = static_cast<std::int32_t>(level.pages.x);
  layout.pagesXY = static_cast<std::int32_t>(level.pages.x * level.pages.y);
  for (int a = 0; a < 3; ++a) layout.last[a] = static_cast<std::int32_t>(level.dims[a] - 2);
  return layout;
}

}  // namespace vl3::tbb_backend
