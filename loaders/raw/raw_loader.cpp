// Raw loader: headerless voxel files described entirely by flags (--dims, --type,
// --endian, --spacing, --origin, --header-bytes); the size must match exactly.
#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

class RawLoader final : public Loader {
 public:
  std::string name() const override { return "raw"; }
  std::vector<std::string> extensions() const override { return {".raw", ".bin", ".dat"}; }

  Volume load(const std::string& path, const LoadOptions& options) const override {
    if (!options.dims) fail(path, "a raw file needs --dims X,Y,Z (or a .nhdr/.mhd header that describes it)");
    if (!options.type) fail(path, "a raw file needs --type (one of " + voxelTypeNames() + ")");
    if (options.headerBytes < 0) fail(path, "--header-bytes must not be negative");
    Geometry geometry;
    geometry.dims = *options.dims;
    geometry.spacing = options.spacing.value_or(glm::dvec3(1.0));
    geometry.origin = options.origin.value_or(glm::dvec3(0.0));
    for (int a = 0; a < 3; ++a)
      if (!(geometry.spacing[a] > 0.0)) fail(path, "--spacing must be positive on every axis");
    const std::int64_t bytes = checkedByteCount(geometry.dims, *options.type, path + ": --dims");
    auto data = readVoxelFiles({path}, options.headerBytes, bytes, "--dims and --type");
    toNativeEndian(*data, *options.type, options.endian.value_or(Endian::Little));
    return Volume(geometry, *options.type, std::move(data));
  }
};

}  // namespace

void registerRawLoader(LoaderRegistry& registry) {
  LoaderRegistry::Entry entry;
  entry.name = "raw";
  entry.summary = "headerless voxels described by --dims/--type/--endian/--spacing";
  entry.factory = [] { return std::make_unique<RawLoader>(); };
  registry.add(std::move(entry));
}

}  // namespace vl3
