// Raw loader: headerless voxel files described entirely by flags (--dims, --type,
// --endian, --spacing, --origin, --header-bytes); the size must match exactly.
#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/loaders/raw_layout.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

class RawLoader final : public Loader {
 public:
  std::string name() const override { return "raw"; }
  std::vector<std::string> extensions() const override { return {".raw", ".bin", ".dat"}; }

  Volume load(const std::string& path, const LoadOptions& options) const override {
    return readRaw(layout(path, options));
  }
  std::optional<VolumeInfo> probe(const std::string& path, const LoadOptions& options) const override {
    const RawLayout raw = layout(path, options);
    checkVoxelFiles(raw.files, raw.offset, checkedByteCount(raw.geometry.dims, raw.type, raw.what), raw.what);
    return VolumeInfo{raw.geometry, raw.type};
  }
  Volume loadRegion(const std::string& path, const LoadOptions& options, const Index3& lo,
                    const Index3& hi) const override {
    return readRawRegion(layout(path, options), lo, hi);
  }

 private:
  RawLayout layout(const std::string& path, const LoadOptions& options) const {
    if (!options.dims) fail(path, "a raw file needs --dims X,Y,Z (or a .nhdr/.mhd header that describes it)");
    if (!options.type) fail(path, "a raw file needs --type (one of " + voxelTypeNames() + ")");
    if (options.headerBytes < 0) fail(path, "--header-bytes must not be negative");
    RawLayout raw;
    raw.geometry.dims = *options.dims;
    raw.geometry.spacing = options.spacing.value_or(glm::dvec3(1.0));
    raw.geometry.origin = options.origin.value_or(glm::dvec3(0.0));
    for (int a = 0; a < 3; ++a)
      if (!(raw.geometry.spacing[a] > 0.0)) fail(path, "--spacing must be positive on every axis");
    checkedByteCount(raw.geometry.dims, *options.type, path + ": --dims");
    raw.files = {path};
    raw.offset = options.headerBytes;
    raw.type = *options.type;
    raw.endian = options.endian.value_or(Endian::Little);
    raw.what = "--dims and --type";
    return raw;
  }
};

}  // namespace

void registerRawLoader(LoaderRegistry& registry) {
  registry.addType<RawLoader>("raw", 0, "headerless voxels described by --dims/--type/--endian/--spacing");
}

}  // namespace vl3
