// The precomputed gradient volume, the choice of `auto` and the cache backends keep it in.
#include "vl3/render/gradients.hpp"

#include <chrono>

#include "vl3/error.hpp"
#include "vl3/render/backend_support.hpp"
#include "vl3/voxel_type.hpp"

namespace vl3 {

const char* gradientMethodName(GradientMethod method) { return nameOf(kGradientMethodNames, method); }

std::uint64_t gradientVolumeBytes(const Index3& dims) {
  return static_cast<std::uint64_t>(dims.x * dims.y * dims.z) * kGradientBytesPerVoxel;
}

namespace {

// Central differences at voxel (x, y, z) of the block, the taps clamped into the volume and the
// block's data: the rule of centralGradient at a lattice point.
template <class T>
class VoxelDifferences {
 public:
  VoxelDifferences(const Volume& data, const Index3& dataLo, const Geometry& global)
      : voxels_(data.voxels<T>()), dims_(data.dims()) {
    for (int a = 0; a < 3; ++a) {
      lo_[a] = std::max<std::int64_t>(0, -dataLo[a]);
      hi_[a] = std::min<std::int64_t>(dims_[a] - 1, global.dims[a] - 1 - dataLo[a]);
    }
  }

  glm::dvec3 operator()(std::int64_t x, std::int64_t y, std::int64_t z) const {
    const std::int64_t at[3] = {x, y, z};
    glm::dvec3 g(0.0);
    for (int a = 0; a < 3; ++a) {
      std::int64_t below[3] = {x, y, z}, above[3] = {x, y, z};
      below[a] = std::clamp(at[a] - 1, lo_[a], hi_[a]);
      above[a] = std::clamp(at[a] + 1, lo_[a], hi_[a]);
      const std::int64_t span = above[a] - below[a];
      if (span <= 0) continue;
      const double difference = (value(above) - value(below)) / static_cast<double>(span);
      if (!std::isfinite(difference)) return glm::dvec3(0.0);
      g[a] = difference;
    }
    return g;
  }

 private:
  double value(const std::int64_t (&i)[3]) const {
    return static_cast<double>(voxels_[i[0] + dims_.x * (i[1] + dims_.y * i[2])]);
  }

  const T* voxels_;
  Index3 dims_;
  std::int64_t lo_[3], hi_[3];
};

template <class Visit>
void eachVoxel(const Index3& dims, const Visit& visit) {
  for (std::int64_t z = 0; z < dims.z; ++z)
    for (std::int64_t y = 0; y < dims.y; ++y)
      for (std::int64_t x = 0; x < dims.x; ++x) visit(x, y, z);
}

}  // namespace

GradientVolume buildGradientVolume(const Volume& data, const Index3& dataLo, const Geometry& global) {
  if (data.sparse()) fail("effects.shading.gradient", "a precomputed gradient volume needs dense data");
  GradientVolume volume;
  volume.dataLo = dataLo;
  volume.dims = data.dims();
  dispatchVoxelType(data.type(), [&](auto tag) {
    using T = typename decltype(tag)::type;
    const VoxelDifferences<T> differences(data, dataLo, global);
    // Two passes, the first for the scale: the differences cost less than keeping them in double.
    double largest = 0.0;
    eachVoxel(volume.dims, [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      const glm::dvec3 g = glm::abs(differences(x, y, z));
      largest = std::max({largest, g.x, g.y, g.z});
    });
    volume.scale = largest / 32767.0;
    const double toInteger = largest > 0.0 ? 32767.0 / largest : 0.0;
    volume.components.assign(4 * static_cast<std::size_t>(data.voxelCount()), 0);
    std::int16_t* out = volume.components.data();
    eachVoxel(volume.dims, [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      const glm::dvec3 g = differences(x, y, z);
      for (int a = 0; a < 3; ++a) out[a] = static_cast<std::int16_t>(std::lround(g[a] * toInteger));
      out += 4;
    });
  });
  return volume;
}

GradientVolume GradientVolume::subBox(const Index3& lo, const Index3& boxDims) const {
  const Index3 from = lo - dataLo;
  for (int a = 0; a < 3; ++a)
    if (from[a] < 0 || from[a] + boxDims[a] > dims[a]) fail("gradients", "a box outside the gradient volume");
  if (from == Index3(0) && boxDims == dims) return *this;
  GradientVolume box{lo, boxDims, scale,
                     std::vector<std::int16_t>(4 * static_cast<std::size_t>(boxDims.x * boxDims.y * boxDims.z))};
  auto out = box.components.begin();
  for (std::int64_t z = 0; z < boxDims.z; ++z)
    for (std::int64_t y = 0; y < boxDims.y; ++y) {
      const auto row = components.begin() +
                       static_cast<std::ptrdiff_t>(4 * (from.x + dims.x * (from.y + y + dims.y * (from.z + z))));
      out = std::copy(row, row + static_cast<std::ptrdiff_t>(4 * boxDims.x), out);
    }
  return box;
}

GradientMethod chooseGradient(GradientMethod asked, const Volume& data, std::uint64_t budgetBytes) {
  if (asked == GradientMethod::Precomputed && data.sparse())
    fail("effects.shading.gradient",
         "'precomputed' needs a dense volume; this one is sparse (choose central, trilinear or auto)");
  if (asked != GradientMethod::Auto) return asked;
  const bool fits = !data.sparse() && gradientVolumeBytes(data.dims()) <= budgetBytes;
  return fits ? GradientMethod::Precomputed : GradientMethod::Central;
}

// Unknown memory gives 0: auto stays with central.
std::uint64_t hostGradientBudget() { return hostMemoryBytes() / 4; }

const GradientVolume* GradientVolumes::prepare(GradientMethod method, const Volume& data, const Index3& dataLo,
                                               const Geometry& global, StageTimer& timer) {
  timer.count(std::string("gradient_") + gradientMethodName(method), 1.0);
  if (method != GradientMethod::Precomputed) {
    timer.count("gradient_bytes", 0.0);
    return nullptr;
  }
  if (volume_.components.empty()) {
    const auto start = std::chrono::steady_clock::now();
    volume_ = buildGradientVolume(data, dataLo, global);
    timer.count("gradient_build_seconds",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  timer.count("gradient_bytes", static_cast<double>(volume_.bytes()));
  return &volume_;
}

}  // namespace vl3
