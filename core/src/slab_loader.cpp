// A volume with one point along an axis has no extent there, so every ray misses it and the
// image is empty. Read it instead as a slab one spacing thick: the slice repeated at ±½
// spacing, which every backend, the decomposition and the cameras handle as any volume.
#include "slab_loader.hpp"

#include <cstring>

namespace vl3 {
namespace {

const char* const kAxisNames = "xyz";

// The axes of one point in `dims`.
std::array<bool, 3> thinAxes(const Index3& dims) { return {dims.x == 1, dims.y == 1, dims.z == 1}; }

Geometry slabGeometry(Geometry g) {
  for (int a = 0; a < 3; ++a)
    if (g.dims[a] == 1) {
      g.dims[a] = 2;
      g.origin[a] -= 0.5 * g.spacing[a];
    }
  return g;
}

// `slice` (one point along each `thin` axis) repeated to the points [lo, hi] of the slab.
Volume repeatedOver(const Volume& slice, const std::array<bool, 3>& thin, const Index3& lo, const Index3& hi) {
  Geometry g = slice.geometry();
  for (int a = 0; a < 3; ++a)
    if (thin[a]) {
      g.dims[a] = hi[a] - lo[a] + 1;
      g.origin[a] += (static_cast<double>(lo[a]) - 0.5) * g.spacing[a];
    }
  Volume slab(g, slice.type());
  const Index3 in = slice.dims();
  const auto size = static_cast<std::int64_t>(voxelSize(slice.type()));
  for (std::int64_t z = 0; z < g.dims.z; ++z)
    for (std::int64_t y = 0; y < g.dims.y; ++y) {
      const std::int64_t from = (thin[2] ? 0 : z) * in.y + (thin[1] ? 0 : y);
      const std::byte* source = slice.bytes() + from * in.x * size;
      std::byte* target = slab.mutableBytes() + (z * g.dims.y + y) * g.dims.x * size;
      if (thin[0])
        for (std::int64_t x = 0; x < g.dims.x; ++x)
          std::memcpy(target + x * size, source, static_cast<std::size_t>(size));
      else
        std::memcpy(target, source, static_cast<std::size_t>(in.x * size));
    }
  return slab;
}

class SlabLoader final : public Loader {
 public:
  explicit SlabLoader(std::unique_ptr<Loader> inner) : inner_(std::move(inner)) {}

  std::string name() const override { return inner_->name(); }
  std::vector<std::string> extensions() const override { return inner_->extensions(); }
  std::vector<std::string> schemes() const override { return inner_->schemes(); }
  bool sniff(std::span<const std::byte> head) const override { return inner_->sniff(head); }
  bool readsDirectories() const override { return inner_->readsDirectories(); }
  bool sniffDirectory(const std::string& path) const override { return inner_->sniffDirectory(path); }

  Volume load(const std::string& path, const LoadOptions& options) const override {
    Volume volume = inner_->load(path, options);
    lastThin_ = thinAxes(volume.dims());
    if (volume.sparse() || !isThin(lastThin_)) return volume;
    return repeatedOver(volume, lastThin_, Index3(0), slabGeometry(volume.geometry()).dims - Index3(1));
  }

  std::optional<VolumeInfo> probe(const std::string& path, const LoadOptions& options) const override {
    auto info = inner_->probe(path, options);
    if (!info) return info;
    lastThin_ = thinAxes(info->geometry.dims);
    info->geometry = slabGeometry(info->geometry);
    return info;
  }

  Volume loadRegion(const std::string& path, const LoadOptions& options, const Index3& lo,
                    const Index3& hi) const override {
    const auto info = inner_->probe(path, options);
    const std::array<bool, 3> thin = info ? thinAxes(info->geometry.dims) : std::array<bool, 3>{};
    if (!isThin(thin)) return inner_->loadRegion(path, options, lo, hi);
    Index3 innerLo = lo, innerHi = hi;
    for (int a = 0; a < 3; ++a)
      if (thin[a]) innerLo[a] = innerHi[a] = 0;
    return repeatedOver(inner_->loadRegion(path, options, innerLo, innerHi), thin, lo, hi);
  }

  // Says so when the header (or, for loaders without probe, the last load) has a one-point axis.
  FileDescription describe(const std::string& path, const LoadOptions& options) const override {
    FileDescription description = inner_->describe(path, options);
    std::array<bool, 3> thin = lastThin_;
    if (!isThin(thin))
      if (const auto info = inner_->probe(path, options)) thin = thinAxes(info->geometry.dims);
    for (int a = 0; a < 3; ++a)
      if (thin[a])
        description.notes.push_back(std::string("one slice along ") + kAxisNames[a] +
                                    ": rendered as a slab one spacing thick (the slice repeated at -/+ half a "
                                    "spacing), seen face on by default (camera.slice)");
    return description;
  }

 private:
  static bool isThin(const std::array<bool, 3>& thin) { return thin[0] || thin[1] || thin[2]; }
  std::unique_ptr<Loader> inner_;
  mutable std::array<bool, 3> lastThin_{};  // what the last load or probe read, for describe
};

}  // namespace

std::unique_ptr<Loader> readingSlicesAsSlabs(std::unique_ptr<Loader> loader) {
  return std::make_unique<SlabLoader>(std::move(loader));
}

}  // namespace vl3
