// Loader 'qvis': QVis .dat headers ("Key: value" lines naming a raw file, its resolution,
// slice thickness and format), as public volume collections ship them beside the voxels.
#include <map>
#include <sstream>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/loaders/raw_layout.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

constexpr std::int64_t kLargestHeader = 64 * 1024;

VoxelType formatType(const std::string& path, const std::string& format) {
  static const std::map<std::string, VoxelType> types = {{"UCHAR", VoxelType::UInt8},   {"CHAR", VoxelType::Int8},
                                                         {"USHORT", VoxelType::UInt16}, {"SHORT", VoxelType::Int16},
                                                         {"UINT", VoxelType::UInt32},   {"INT", VoxelType::Int32},
                                                         {"FLOAT", VoxelType::Float32}, {"DOUBLE", VoxelType::Float64}};
  const auto it = types.find(format);
  if (it == types.end())
    fail(path, "field 'Format': '" + format + "' is not a QVis format (UCHAR, CHAR, USHORT, SHORT, UINT, INT, FLOAT, " +
                   "DOUBLE)");
  return it->second;
}

// The "Key: value" fields, each key once; a line of another shape is refused with its number.
std::map<std::string, std::string> readFields(const std::string& path) {
  if (fileSize(path) > kLargestHeader) fail(path, "is larger than any QVis .dat header (64 KiB)");
  std::istringstream text(readTextFile(path));
  std::map<std::string, std::string> fields;
  std::string line;
  for (int number = 1; std::getline(text, line); ++number) {
    line = trim(line);
    if (line.empty()) continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos || colon == 0)
      fail(path, "line " + std::to_string(number) + " '" + line + "' is not 'Key: value'");
    const std::string key = trim(line.substr(0, colon));
    if (!fields.emplace(key, trim(line.substr(colon + 1))).second)
      fail(path, "line " + std::to_string(number) + ": field '" + key + "' is given twice");
  }
  return fields;
}

std::string required(const std::string& path, const std::map<std::string, std::string>& fields,
                     const std::string& key) {
  const auto it = fields.find(key);
  if (it == fields.end() || it->second.empty()) fail(path, "missing required field '" + key + "'");
  return it->second;
}

// A field of three numbers (Resolution, SliceThickness).
std::vector<std::string> threeWords(const std::string& path, const std::string& key, const std::string& value) {
  const auto words = splitWords(value);
  if (words.size() != 3) fail(path, "field '" + key + "' must hold three numbers, not '" + value + "'");
  return words;
}

RawLayout parseHeader(const std::string& path, const LoadOptions& options) {
  const auto fields = readFields(path);
  auto optional = [&](const std::string& key, const std::string& expected) {
    const auto it = fields.find(key);
    if (it != fields.end() && it->second != expected)
      fail(path, "field '" + key + "' is '" + it->second + "'; vl3 reads " + expected + " volumes");
  };
  optional("ObjectType", "TEXTURE_VOLUME_OBJECT");
  optional("GridType", "EQUIDISTANT");
  optional("ObjectModel", "I");  // one intensity per voxel: RGBA volumes are not scalar fields
  RawLayout raw;
  raw.what = path;
  raw.type = formatType(path, required(path, fields, "Format"));
  const auto resolution = threeWords(path, "Resolution", required(path, fields, "Resolution"));
  for (int a = 0; a < 3; ++a)
    raw.geometry.dims[a] = parseIntegerField(path, "field 'Resolution'", resolution[static_cast<std::size_t>(a)], 1,
                                             std::int64_t{1} << 40);
  if (fields.count("SliceThickness")) {
    const auto thickness = threeWords(path, "SliceThickness", fields.at("SliceThickness"));
    for (int a = 0; a < 3; ++a) {
      raw.geometry.spacing[a] =
          parseNumberField(path, "field 'SliceThickness'", thickness[static_cast<std::size_t>(a)]);
      if (!(raw.geometry.spacing[a] > 0.0)) fail(path, "field 'SliceThickness' must be positive on every axis");
    }
  }
  for (const char* key : {"Endianness", "Endianess"}) {  // both spellings are written
    if (!fields.count(key)) continue;
    const std::string& order = fields.at(key);
    if (order != "LITTLE_ENDIAN" && order != "BIG_ENDIAN")
      fail(path, std::string("field '") + key + "' is '" + order + "', not LITTLE_ENDIAN or BIG_ENDIAN");
    raw.endian = order == "BIG_ENDIAN" ? Endian::Big : Endian::Little;
  }
  if (options.spacing) raw.geometry.spacing = *options.spacing;
  if (options.origin) raw.geometry.origin = *options.origin;
  checkedByteCount(raw.geometry.dims, raw.type, path + ": field 'Resolution'");
  raw.files = {joinPath(directoryOf(path), required(path, fields, "ObjectFileName"))};
  return raw;
}

class QvisLoader final : public RawLayoutLoader {
 public:
  std::string name() const override { return "qvis"; }
  std::vector<std::string> extensions() const override { return {".dat"}; }
  // The first field QVis writes; the raw loader's .dat files (bare voxels) lack it.
  bool sniff(std::span<const std::byte> head) const override {
    const std::string text(reinterpret_cast<const char*>(head.data()), head.size());
    return text.rfind("ObjectFileName:", 0) == 0 || text.find("\nObjectFileName:") != std::string::npos;
  }

  FileDescription describe(const std::string& path, const LoadOptions& options) const override {
    const RawLayout raw = parseHeader(path, options);
    FileDescription description;
    description.notes.push_back("QVis header: voxels in " + raw.files.front() + ", " +
                                (raw.endian == Endian::Big ? "big" : "little") + "-endian");
    return description;
  }

 protected:
  RawLayout layout(const std::string& path, const LoadOptions& options) const override {
    return parseHeader(path, options);
  }
};

}  // namespace

void registerQvisLoader(LoaderRegistry& registry) {
  registry.addType<QvisLoader>("qvis", 0, "QVis .dat headers (ObjectFileName, Resolution, SliceThickness, Format)");
}

}  // namespace vl3
