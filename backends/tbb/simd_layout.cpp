// Run-time CPU check and block layout for the AVX2 path, compiled for the
// baseline ISA because they run before anyone knows whether AVX2 exists.
#include <limits>

#include "simd_march.hpp"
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

SimdLayout simdLayout(const Volume& data) {
  SimdLayout layout;
  const Index3& n = data.dims();
  const std::int64_t limit = std::numeric_limits<std::int32_t>::max() / 8;
  if (n.x < 2 || n.y < 2 || n.z < 2 || data.voxelCount() > limit) return layout;
  layout.usable = cpuHasAvx2();
  layout.strideY = static_cast<std::int32_t>(n.x);
  layout.strideZ = static_cast<std::int32_t>(n.x * n.y);
  for (int a = 0; a < 3; ++a) layout.last[a] = static_cast<std::int32_t>(n[a] - 2);
  // A 32-bit gather at voxel offset o reads bytes [o * size, o * size + 4).
  layout.lastSafeOffset =
      (static_cast<std::int64_t>(data.byteSize()) - 4) / static_cast<std::int64_t>(voxelSize(data.type()));
  return layout;
}

}  // namespace vl3::tbb_backend
