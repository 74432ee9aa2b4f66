// MetaImage loader: .mhd (detached) and .mha (LOCAL data after the header),
// raw or zlib-compressed, either byte order.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/loaders/raw_layout.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

std::vector<double> numbers(const std::string& path, const std::string& key, const std::string& text) {
  std::vector<double> values;
  std::istringstream in(text);
  std::string word;
  while (in >> word) values.push_back(parseNumberField(path, "field '" + key + "'", word));
  return values;
}

VoxelType parseType(const std::string& path, const std::string& name) {
  static const std::map<std::string, VoxelType> types = {
      {"MET_UCHAR", VoxelType::UInt8},   {"MET_CHAR", VoxelType::Int8},     {"MET_USHORT", VoxelType::UInt16},
      {"MET_SHORT", VoxelType::Int16},   {"MET_UINT", VoxelType::UInt32},   {"MET_INT", VoxelType::Int32},
      {"MET_FLOAT", VoxelType::Float32}, {"MET_DOUBLE", VoxelType::Float64}};
  const auto it = types.find(name);
  if (it == types.end()) fail(path, "field 'ElementType': unsupported type '" + name + "'");
  return it->second;
}

bool isTrue(const std::string& value) { return value == "True" || value == "true" || value == "1"; }

class MetaImageLoader final : public Loader {
 public:
  std::string name() const override { return "metaimage"; }
  std::vector<std::string> extensions() const override { return {".mhd", ".mha"}; }
  bool sniff(std::span<const std::byte> head) const override {
    const std::string text(reinterpret_cast<const char*>(head.data()), head.size());
    return text.rfind("ObjectType", 0) == 0 || text.rfind("NDims", 0) == 0;
  }

  Volume load(const std::string& path, const LoadOptions& options) const override {
    bool compressed = false;
    const RawLayout raw = parse(path, options, compressed);
    if (!compressed) return readRaw(raw);
    auto data = inflateFilesExactly({raw.files.front()}, std::max<std::int64_t>(raw.offset, 0),
                                    checkedByteCount(raw.geometry.dims, raw.type, path), raw.files.front());
    toNativeEndian(*data, raw.type, raw.endian);
    return Volume(raw.geometry, raw.type, std::move(data));
  }
  std::optional<VolumeInfo> probe(const std::string& path, const LoadOptions& options) const override {
    bool compressed = false;
    const RawLayout raw = parse(path, options, compressed);
    if (compressed) return std::nullopt;
    checkVoxelFiles(raw.files, raw.offset, checkedByteCount(raw.geometry.dims, raw.type, raw.what), raw.what);
    return VolumeInfo{raw.geometry, raw.type};
  }
  Volume loadRegion(const std::string& path, const LoadOptions& options, const Index3& lo,
                    const Index3& hi) const override {
    bool compressed = false;
    return readRawRegion(parse(path, options, compressed), lo, hi);
  }

 private:
  RawLayout parse(const std::string& path, const LoadOptions& options, bool& compressed) const {
    const std::int64_t size = fileSize(path);
    const auto head = readFileBytes(path, 0, std::min<std::int64_t>(size, 1 << 20));
    const std::string text(reinterpret_cast<const char*>(head.data()), head.size());
    std::map<std::string, std::string> fields;
    std::int64_t localOffset = -1;
    std::size_t pos = 0;
    while (pos < text.size()) {
      const std::size_t end = text.find('\n', pos);
      const std::string line = trim(text.substr(pos, end == std::string::npos ? std::string::npos : end - pos));
      pos = end == std::string::npos ? text.size() : end + 1;
      if (line.empty()) continue;
      const auto eq = line.find('=');
      if (eq == std::string::npos) fail(path, "malformed header line '" + line + "' (expected 'Key = Value')");
      const std::string key = trim(line.substr(0, eq));
      fields[key] = trim(line.substr(eq + 1));
      if (key == "ElementDataFile") {  // always the last field
        localOffset = static_cast<std::int64_t>(pos);
        break;
      }
    }
    auto field = [&](const std::string& key) -> std::string {
      const auto it = fields.find(key);
      if (it == fields.end()) fail(path, "missing required field '" + key + "'");
      return it->second;
    };
    const auto ndims = static_cast<int>(parseIntegerField(path, "field 'NDims'", field("NDims"), 2, 3));
    if (ndims < 2 || ndims > 3) fail(path, "field 'NDims' is " + std::to_string(ndims) + "; vl3 reads 2D or 3D images");
    const auto sizeWords = splitWords(field("DimSize"));
    if (static_cast<int>(sizeWords.size()) != ndims)
      fail(path, "field 'DimSize' must list " + std::to_string(ndims) + " sizes");
    if (fields.count("ElementNumberOfChannels") && field("ElementNumberOfChannels") != "1")
      fail(path,
           "field 'ElementNumberOfChannels' is " + field("ElementNumberOfChannels") + "; vl3 reads scalar images");
    const VoxelType type = parseType(path, field("ElementType"));
    Geometry geometry;
    geometry.dims = Index3(1);
    for (int a = 0; a < ndims; ++a)
      geometry.dims[a] =
          parseIntegerField(path, "field 'DimSize'", sizeWords[static_cast<std::size_t>(a)], -(1LL << 50), 1LL << 50);
    for (const char* key : {"ElementSpacing", "ElementSize"}) {
      if (!fields.count(key)) continue;
      const auto s = numbers(path, key, fields[key]);
      for (int a = 0; a < ndims && a < static_cast<int>(s.size()); ++a)
        geometry.spacing[a] = s[static_cast<std::size_t>(a)];
      break;
    }
    for (const char* key : {"Offset", "Origin", "Position"}) {
      if (!fields.count(key)) continue;
      const auto o = numbers(path, key, fields[key]);
      for (int a = 0; a < ndims && a < static_cast<int>(o.size()); ++a)
        geometry.origin[a] = o[static_cast<std::size_t>(a)];
      break;
    }
    for (int a = 0; a < 3; ++a)
      if (!(geometry.spacing[a] > 0.0)) fail(path, "field 'ElementSpacing': spacing must be positive on every axis");
    if (options.spacing) geometry.spacing = *options.spacing;
    if (options.origin) geometry.origin = *options.origin;

    checkedByteCount(geometry.dims, type, path + ": field 'DimSize'");
    const std::string dataFile = field("ElementDataFile");
    const bool local = dataFile == "LOCAL" || dataFile == "Local" || dataFile == "local";
    if (dataFile.rfind("LIST", 0) == 0 || dataFile.find('%') != std::string::npos)
      fail(path, "field 'ElementDataFile': multi-file form '" + dataFile + "' is not supported");
    const std::string file = local ? path : joinPath(directoryOf(path), dataFile);
    std::int64_t offset = local ? localOffset : 0;
    if (fields.count("HeaderSize"))
      offset = parseIntegerField(path, "field 'HeaderSize'", fields["HeaderSize"], -1, 1LL << 50);
    compressed = fields.count("CompressedData") && isTrue(fields["CompressedData"]);
    bool bigEndian = false;
    for (const char* key : {"ElementByteOrderMSB", "BinaryDataByteOrderMSB"})
      if (fields.count(key)) bigEndian = isTrue(fields[key]);
    RawLayout raw;
    raw.geometry = geometry;
    raw.type = type;
    raw.files = {file};
    raw.offset = offset;
    raw.endian = bigEndian ? Endian::Big : Endian::Little;
    raw.what = path + " (fields 'DimSize' and 'ElementType')";
    return raw;
  }
};

}  // namespace

void registerMetaImageLoader(LoaderRegistry& registry) {
  registry.addType<MetaImageLoader>("metaimage", 0, "MetaImage headers (.mhd, .mha), raw or zlib data");
}

}  // namespace vl3
