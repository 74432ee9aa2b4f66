// Synthetic source: "synthetic:NAME:SIZE[:TYPE]" with SIZE either N (a cube) or XxYxZ,
// e.g. synthetic:marschner-lobb:256 or synthetic:field:512x512x256:uint16.
#include <sstream>

#include "vl3/error.hpp"
#include "vl3/registry.hpp"
#include "vl3/scene.hpp"
#include "vl3/synthetic.hpp"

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
    const auto parts = split(source, ':');
    if (parts.size() < 3 || parts.size() > 4)
      fail(source,
           "expected synthetic:NAME:SIZE[:TYPE], e.g. synthetic:marschner-lobb:64 or "
           "synthetic:field:256x256x128:uint16");
    const auto sizes = split(parts[2], 'x');
    Index3 dims;
    if (sizes.size() == 1) {
      dims = parseDims(parts[2] + "," + parts[2] + "," + parts[2], source + ": size");
    } else if (sizes.size() == 3) {
      dims = parseDims(sizes[0] + "," + sizes[1] + "," + sizes[2], source + ": size");
    } else {
      fail(source, "size must be N or XxYxZ, got '" + parts[2] + "'");
    }
    VoxelType type = options.type.value_or(VoxelType::UInt8);
    if (parts.size() == 4) {
      const auto parsed = parseVoxelType(parts[3]);
      if (!parsed) fail(source, "unknown voxel type '" + parts[3] + "' (expected one of " + voxelTypeNames() + ")");
      type = *parsed;
    }
    Volume volume = makeSyntheticVolume(parts[1], dims, type);
    if (options.spacing) volume.geometry().spacing = *options.spacing;
    if (options.origin) volume.geometry().origin = *options.origin;
    return volume;
  }
};

}  // namespace

void registerSyntheticLoader(LoaderRegistry& registry) {
  LoaderRegistry::Entry entry;
  entry.name = "synthetic";
  entry.summary = "procedural volumes: synthetic:marschner-lobb:N, synthetic:field:XxYxZ[:type]";
  entry.factory = [] { return std::make_unique<SyntheticLoader>(); };
  registry.add(std::move(entry));
}

}  // namespace vl3
