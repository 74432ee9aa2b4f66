// Raw loader: headerless voxel files described by flags (--dims, --type, --endian, --spacing,
// --origin, --header-bytes) or by a name NAME_XxYxZ_TYPE.raw; the size must match exactly.
#include <filesystem>
#include <sstream>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/loaders/raw_layout.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

// What a name such as `bonsai_256x256x256_uint8.raw` says of its voxels (the convention of the
// Open SciVis Datasets collection and others).
struct NamedLayout {
  Index3 dims;
  VoxelType type;
  std::string text;  // "256x256x256_uint8", for messages
};

std::optional<std::int64_t> positiveCount(const std::string& digits) {
  if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos)
    return std::nullopt;
  const std::int64_t value = std::stoll(digits);
  return value > 0 ? std::optional(value) : std::nullopt;
}

std::optional<NamedLayout> layoutInName(const std::string& path) {
  const std::string stem = std::filesystem::path(path).stem().string();
  const std::size_t typeAt = stem.rfind('_');
  if (typeAt == std::string::npos || typeAt == 0) return std::nullopt;
  const std::size_t dimsAt = stem.rfind('_', typeAt - 1);
  if (dimsAt == std::string::npos || dimsAt == 0) return std::nullopt;  // NAME_ comes first
  const auto type = parseVoxelType(stem.substr(typeAt + 1));
  const std::string dims = stem.substr(dimsAt + 1, typeAt - dimsAt - 1);
  const std::size_t x1 = dims.find('x'), x2 = x1 == std::string::npos ? x1 : dims.find('x', x1 + 1);
  if (!type || x2 == std::string::npos) return std::nullopt;
  const auto nx = positiveCount(dims.substr(0, x1)), ny = positiveCount(dims.substr(x1 + 1, x2 - x1 - 1)),
             nz = positiveCount(dims.substr(x2 + 1));
  if (!nx || !ny || !nz) return std::nullopt;
  return NamedLayout{Index3(*nx, *ny, *nz), *type, stem.substr(dimsAt + 1)};
}

const char* const kConvention = "NAME_XxYxZ_TYPE.raw, such as bonsai_256x256x256_uint8.raw";

class RawLoader final : public RawLayoutLoader {
 public:
  std::string name() const override { return "raw"; }
  std::vector<std::string> extensions() const override { return {".raw", ".bin", ".dat"}; }

  FileDescription describe(const std::string& path, const LoadOptions& options) const override {
    FileDescription description;
    description.notes.push_back("raw voxels: " + layout(path, options).what);
    return description;
  }

 protected:
  RawLayout layout(const std::string& path, const LoadOptions& options) const override {
    const auto named = layoutInName(path);
    if (!named && (!options.dims || !options.type))
      fail(path, std::string("a raw file needs --dims X,Y,Z and --type (one of ") + voxelTypeNames() +
                     "), a name that gives them (" + kConvention + ") or a .nhdr/.mhd header that describes it");
    if (options.headerBytes < 0) fail(path, "--header-bytes must not be negative");
    RawLayout raw;
    raw.geometry.dims = options.dims.value_or(named ? named->dims : Index3(0));
    raw.type = options.type.value_or(named ? named->type : VoxelType::UInt8);
    raw.geometry.spacing = options.spacing.value_or(glm::dvec3(1.0));
    raw.geometry.origin = options.origin.value_or(glm::dvec3(0.0));
    for (int a = 0; a < 3; ++a)
      if (!(raw.geometry.spacing[a] > 0.0)) fail(path, "--spacing must be positive on every axis");
    raw.files = {path};
    raw.offset = options.headerBytes;
    raw.endian = options.endian.value_or(Endian::Little);
    raw.what = describeSource(raw, named, options);
    checkedByteCount(raw.geometry.dims, raw.type, path + ": " + raw.what);
    return raw;
  }

  // Where the dims and type came from, as the size check and `vl3 info` say it.
  static std::string describeSource(const RawLayout& raw, const std::optional<NamedLayout>& named,
                                    const LoadOptions& options) {
    const Index3& d = raw.geometry.dims;
    std::ostringstream text;
    text << d.x << "x" << d.y << "x" << d.z << " " << voxelTypeName(raw.type) << " (";
    if (!named)
      text << "--dims and --type";
    else if (!options.dims && !options.type)
      text << "from the file name's " << named->text;
    else
      text << (options.dims ? "--dims" : "the name's dims") << " and " << (options.type ? "--type" : "the name's type")
           << "; the name says " << named->text;
    text << ")";
    return text.str();
  }
};

}  // namespace

void registerRawLoader(LoaderRegistry& registry) {
  registry.addType<RawLoader>("raw", 0,
                              "headerless voxels described by --dims/--type/--endian/--spacing or a name "
                              "NAME_XxYxZ_TYPE.raw");
}

}  // namespace vl3
