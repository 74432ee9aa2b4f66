// Synthetic source: "synthetic:NAME:SIZE[:TYPE]" with SIZE either N (a cube) or XxYxZ,
// e.g. synthetic:marschner-lobb:256 or synthetic:field:512x512x256:uint16; synthetic:sparse:N
// is a sparse volume (5% of voxels active) that is never dense.
#include <sstream>

#include "vl3/error.hpp"
#include "vl3/loaders/sparse_loader.hpp"
#include "vl3/loaders/synthetic.hpp"
#include "vl3/parse.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, separator)) parts.push_back(part);
  return parts;
}

class SyntheticLoader final : public Loader {
 public:
  std::string name() const override { return "synthetic"; }
  std::vector<std::string> schemes() const override { return {"synthetic:"}; }

  Volume load(const std::string& source, const LoadOptions& options) const override {
    const VolumeInfo info = sourceInfo(source, options);
    return loadRegion(source, options, Index3(0), info.geometry.dims - Index3(1));
  }
  std::optional<VolumeInfo> probe(const std::string& source, const LoadOptions& options) const override {
    return sourceInfo(source, options);
  }
  Volume loadRegion(const std::string& source, const LoadOptions& options, const Index3& lo,
                    const Index3& hi) const override {
    const VolumeInfo info = sourceInfo(source, options);
    if (split(source, ':')[1] == "sparse") {
      const LatticeWindow window = latticeWindow(info.geometry.dims, lo, hi);
      return sparseRegion(makeSparseBlobs(info.geometry, window), lo, hi, window.origin);
    }
    Volume volume = makeSyntheticRegion(split(source, ':')[1], info.geometry.dims, info.type, lo, hi);
    volume.geometry() = regionGeometry(info.geometry, lo, hi);
    return volume;
  }

 private:
  VolumeInfo sourceInfo(const std::string& source, const LoadOptions& options) const {
    const auto parts = split(source, ':');
    if (parts.size() < 3 || parts.size() > 4)
      fail(source,
           "expected synthetic:NAME:SIZE[:TYPE], e.g. synthetic:marschner-lobb:64 or "
           "synthetic:field:256x256x128:uint16");
    if (parts[1] != "marschner-lobb" && parts[1] != "field" && parts[1] != "sparse")
      fail("synthetic:" + parts[1],
           "unknown synthetic volume '" + parts[1] + "' (known: marschner-lobb, field, sparse)");
    const auto sizes = split(parts[2], 'x');
    VolumeInfo info;
    if (sizes.size() == 1) {
      info.geometry.dims = parseDims(parts[2] + "," + parts[2] + "," + parts[2], source + ": size");
    } else if (sizes.size() == 3) {
      info.geometry.dims = parseDims(sizes[0] + "," + sizes[1] + "," + sizes[2], source + ": size");
    } else {
      fail(source, "size must be N or XxYxZ, got '" + parts[2] + "'");
    }
    info.type = parts[1] == "sparse" ? VoxelType::Float32 : options.type.value_or(VoxelType::UInt8);
    if (parts.size() == 4) {
      const auto parsed = parseVoxelType(parts[3]);
      if (!parsed) fail(source, "unknown voxel type '" + parts[3] + "' (expected one of " + voxelTypeNames() + ")");
      info.type = *parsed;
    }
    if (options.spacing) info.geometry.spacing = *options.spacing;
    if (options.origin) info.geometry.origin = *options.origin;
    return info;
  }
};

}  // namespace

void registerSyntheticLoader(LoaderRegistry& registry) {
  registry.addType<SyntheticLoader>("synthetic", 0,
                                    "procedural volumes: synthetic:marschner-lobb:N, synthetic:field:XxYxZ[:type], "
                                    "synthetic:sparse:N (5% active, kept sparse)");
}

}  // namespace vl3
