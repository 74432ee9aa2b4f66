// NRRD loader: attached (.nrrd) and detached (.nhdr) headers, raw or gzip data,
// single data files, "LIST" and the multi-file "name.%d min max step" form.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

struct Header {
  std::map<std::string, std::string> fields;
  std::vector<std::string> listedFiles;  // "data file: LIST" lines
  std::int64_t dataOffset = -1;          // attached data starts here
};

Header parseHeader(const std::string& path, const std::string& text) {
  if (text.rfind("NRRD000", 0) != 0) fail(path, "not a NRRD file (no NRRD000X magic on the first line)");
  Header header;
  std::size_t pos = text.find('\n');
  bool listing = false;
  while (pos != std::string::npos && pos + 1 <= text.size()) {
    const std::size_t start = pos + 1;
    const std::size_t end = text.find('\n', start);
    const std::string line = trim(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
    pos = end;
    if (line.empty()) {
      if (end != std::string::npos) header.dataOffset = static_cast<std::int64_t>(end + 1);
      break;
    }
    if (listing) {
      header.listedFiles.push_back(line);
      continue;
    }
    if (line[0] == '#' || line.find(":=") != std::string::npos) continue;
    const auto colon = line.find(": ");
    if (colon == std::string::npos) fail(path, "malformed header line '" + line + "' (expected 'field: value')");
    std::string key = line.substr(0, colon);
    if (key == "datafile") key = "data file";
    header.fields[key] = trim(line.substr(colon + 2));
    if (key == "data file" && header.fields[key].rfind("LIST", 0) == 0) listing = true;
  }
  return header;
}

VoxelType parseType(const std::string& path, const std::string& name) {
  static const std::map<std::string, VoxelType> types = {{"signed char", VoxelType::Int8},
                                                         {"int8", VoxelType::Int8},
                                                         {"int8_t", VoxelType::Int8},
                                                         {"uchar", VoxelType::UInt8},
                                                         {"unsigned char", VoxelType::UInt8},
                                                         {"uint8", VoxelType::UInt8},
                                                         {"uint8_t", VoxelType::UInt8},
                                                         {"short", VoxelType::Int16},
                                                         {"short int", VoxelType::Int16},
                                                         {"signed short", VoxelType::Int16},
                                                         {"signed short int", VoxelType::Int16},
                                                         {"int16", VoxelType::Int16},
                                                         {"int16_t", VoxelType::Int16},
                                                         {"ushort", VoxelType::UInt16},
                                                         {"unsigned short", VoxelType::UInt16},
                                                         {"unsigned short int", VoxelType::UInt16},
                                                         {"uint16", VoxelType::UInt16},
                                                         {"uint16_t", VoxelType::UInt16},
                                                         {"int", VoxelType::Int32},
                                                         {"signed int", VoxelType::Int32},
                                                         {"int32", VoxelType::Int32},
                                                         {"int32_t", VoxelType::Int32},
                                                         {"uint", VoxelType::UInt32},
                                                         {"unsigned int", VoxelType::UInt32},
                                                         {"uint32", VoxelType::UInt32},
                                                         {"uint32_t", VoxelType::UInt32},
                                                         {"float", VoxelType::Float32},
                                                         {"double", VoxelType::Float64}};
  const auto it = types.find(name);
  if (it == types.end())
    fail(path, "field 'type': unsupported NRRD type '" + name + "' (8-, 16-, 32-bit integers, float and double are)");
  return it->second;
}

double parseNumber(const std::string& path, const std::string& field, const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  fail(path, "field '" + field + "': '" + text + "' is not a number");
}

// "(1,0,0) (0,2,0) (0,0,3)" -> vectors; "none" entries are skipped.
std::vector<glm::dvec3> parseVectors(const std::string& path, const std::string& field, const std::string& text) {
  std::vector<glm::dvec3> vectors;
  std::size_t pos = 0;
  while ((pos = text.find('(', pos)) != std::string::npos) {
    const auto close = text.find(')', pos);
    if (close == std::string::npos) fail(path, "field '" + field + "': unbalanced parentheses");
    std::stringstream in(text.substr(pos + 1, close - pos - 1));
    glm::dvec3 v(0.0);
    std::string part;
    for (int a = 0; a < 3 && std::getline(in, part, ','); ++a) v[a] = parseNumber(path, field, trim(part));
    vectors.push_back(v);
    pos = close + 1;
  }
  return vectors;
}

std::vector<std::string> dataFiles(const std::string& path, const Header& header, std::int64_t& skip) {
  const std::string dir = directoryOf(path);
  const auto it = header.fields.find("data file");
  if (it == header.fields.end()) {
    if (header.dataOffset < 0) fail(path, "attached NRRD has no blank line before its data");
    skip = header.dataOffset;
    return {path};
  }
  const auto parts = splitWords(it->second);
  if (parts.empty()) fail(path, "field 'data file' is empty");
  std::vector<std::string> files;
  if (parts[0] == "LIST") {
    for (const auto& name : header.listedFiles) files.push_back(joinPath(dir, name));
  } else if (parts.size() >= 4 && parts[0].find('%') != std::string::npos) {
    const long min = std::stol(parts[1]), max = std::stol(parts[2]), step = std::stol(parts[3]);
    if (step == 0 || (max - min) / step < 0) fail(path, "field 'data file': bad range in '" + it->second + "'");
    for (long i = min; step > 0 ? i <= max : i >= max; i += step) {
      char name[4096];
      std::snprintf(name, sizeof name, parts[0].c_str(), static_cast<int>(i));
      files.push_back(joinPath(dir, name));
    }
  } else {
    files.push_back(joinPath(dir, it->second));
  }
  return files;
}

class NrrdLoader final : public Loader {
 public:
  std::string name() const override { return "nrrd"; }
  std::vector<std::string> extensions() const override { return {".nrrd", ".nhdr"}; }
  bool sniff(std::span<const std::byte> head) const override {
    return head.size() >= 7 && std::memcmp(head.data(), "NRRD000", 7) == 0;
  }

  Volume load(const std::string& path, const LoadOptions& options) const override {
    std::string encoding;
    const RawLayout raw = parse(path, options, encoding);
    if (encoding == "raw") return readRaw(raw);
    std::vector<std::byte> compressed;
    for (std::size_t i = 0; i < raw.files.size(); ++i) {
      const auto part = readFileBytes(raw.files[i], i == 0 ? raw.offset : 0);
      compressed.insert(compressed.end(), part.begin(), part.end());
    }
    auto data = inflateExactly(compressed, checkedByteCount(raw.geometry.dims, raw.type, path), path);
    toNativeEndian(*data, raw.type, raw.endian);
    return Volume(raw.geometry, raw.type, std::move(data));
  }
  std::optional<VolumeInfo> probe(const std::string& path, const LoadOptions& options) const override {
    std::string encoding;
    const RawLayout raw = parse(path, options, encoding);
    if (encoding != "raw") return std::nullopt;
    checkVoxelFiles(raw.files, raw.offset, checkedByteCount(raw.geometry.dims, raw.type, raw.what), raw.what);
    return VolumeInfo{raw.geometry, raw.type};
  }
  Volume loadRegion(const std::string& path, const LoadOptions& options, const Index3& lo,
                    const Index3& hi) const override {
    std::string encoding;
    return readRawRegion(parse(path, options, encoding), lo, hi);
  }

 private:
  // The header as a raw layout; `encoding` is "raw" or "gzip".
  RawLayout parse(const std::string& path, const LoadOptions& options, std::string& encoding) const {
    const std::int64_t size = fileSize(path);
    const auto headBytes = readFileBytes(path, 0, std::min<std::int64_t>(size, 1 << 20));
    const Header header =
        parseHeader(path, std::string(reinterpret_cast<const char*>(headBytes.data()), headBytes.size()));
    auto field = [&](const std::string& key) -> std::string {
      const auto it = header.fields.find(key);
      if (it == header.fields.end()) fail(path, "missing required field '" + key + "'");
      return it->second;
    };
    const VoxelType type = parseType(path, field("type"));
    const int dimension = static_cast<int>(parseNumber(path, "dimension", field("dimension")));
    const auto sizeWords = splitWords(field("sizes"));
    if (static_cast<int>(sizeWords.size()) != dimension)
      fail(path, "field 'sizes' lists " + std::to_string(sizeWords.size()) + " sizes for dimension " +
                     std::to_string(dimension));
    if (dimension < 2 || dimension > 3)
      fail(path, "field 'dimension' is " + std::to_string(dimension) + "; vl3 reads scalar 2D or 3D NRRDs");
    if (header.fields.count("kinds")) {
      const auto kinds = splitWords(header.fields.at("kinds"));
      for (const auto& kind : kinds)
        if (kind != "domain" && kind != "space" && kind != "time" && kind != "list" && kind != "???" && kind != "none")
          fail(path, "field 'kinds': axis kind '" + kind + "' is not a spatial axis; vl3 reads scalar volumes only");
    }
    Geometry geometry;
    geometry.dims = Index3(1);
    for (int a = 0; a < dimension; ++a) {
      const double n = parseNumber(path, "sizes", sizeWords[static_cast<std::size_t>(a)]);
      if (n != std::floor(n))
        fail(path, "field 'sizes': '" + sizeWords[static_cast<std::size_t>(a)] + "' is not an integer");
      geometry.dims[a] = static_cast<std::int64_t>(n);
    }
    if (header.fields.count("spacings")) {
      const auto s = splitWords(header.fields.at("spacings"));
      for (int a = 0; a < dimension && a < static_cast<int>(s.size()); ++a)
        if (s[static_cast<std::size_t>(a)] != "nan")
          geometry.spacing[a] = parseNumber(path, "spacings", s[static_cast<std::size_t>(a)]);
    }
    if (header.fields.count("space directions")) {
      const auto directions = parseVectors(path, "space directions", header.fields.at("space directions"));
      for (int a = 0; a < dimension && a < static_cast<int>(directions.size()); ++a)
        geometry.spacing[a] = glm::length(directions[static_cast<std::size_t>(a)]);
    }
    if (header.fields.count("space origin")) {
      const auto origin = parseVectors(path, "space origin", header.fields.at("space origin"));
      if (!origin.empty()) geometry.origin = origin.front();
    }
    for (int a = 0; a < 3; ++a)
      if (!(geometry.spacing[a] > 0.0)) fail(path, "field 'spacings': spacing must be positive on every axis");
    if (options.spacing) geometry.spacing = *options.spacing;
    if (options.origin) geometry.origin = *options.origin;

    checkedByteCount(geometry.dims, type, path + ": field 'sizes'");
    RawLayout raw;
    raw.geometry = geometry;
    raw.type = type;
    raw.files = dataFiles(path, header, raw.offset);
    if (header.fields.count("byte skip")) {
      raw.offset = static_cast<std::int64_t>(parseNumber(path, "byte skip", header.fields.at("byte skip")));
      if (raw.offset < -1) fail(path, "field 'byte skip' must be -1 or more");
    }
    encoding = header.fields.count("encoding") ? header.fields.at("encoding") : "raw";
    if (encoding == "gz") encoding = "gzip";
    if (encoding != "raw" && encoding != "gzip")
      fail(path, "field 'encoding': '" + encoding + "' is not supported (raw and gzip are)");
    if (encoding == "gzip" && raw.offset < 0) fail(path, "field 'byte skip': -1 is not allowed with gzip encoding");
    const std::string endian = header.fields.count("endian") ? header.fields.at("endian") : "little";
    const auto parsedEndian = parseEndian(endian);
    if (!parsedEndian && voxelSize(type) > 1) fail(path, "field 'endian': '" + endian + "' (expected little or big)");
    raw.endian = parsedEndian.value_or(Endian::Little);
    raw.what = path + " (field 'sizes' and 'type')";
    return raw;
  }
};

}  // namespace

void registerNrrdLoader(LoaderRegistry& registry) {
  registry.addType<NrrdLoader>("nrrd", 0,
                               "NRRD attached/detached headers (.nrrd, .nhdr), raw or gzip, multi-file data");
}

}  // namespace vl3
