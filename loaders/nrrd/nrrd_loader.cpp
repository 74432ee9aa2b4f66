// NRRD loader: attached (.nrrd) and detached (.nhdr) headers, raw or gzip data,
// single data files, "LIST" and the multi-file "name.%d min max step" form.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/loaders/array_decoding.hpp"
#include "vl3/loaders/raw_layout.hpp"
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

ElementType parseType(const std::string& path, const std::string& name) {
  static const std::map<std::string, ElementType> types = {{"signed char", ElementType::Int8},
                                                           {"int8", ElementType::Int8},
                                                           {"int8_t", ElementType::Int8},
                                                           {"uchar", ElementType::UInt8},
                                                           {"unsigned char", ElementType::UInt8},
                                                           {"uint8", ElementType::UInt8},
                                                           {"uint8_t", ElementType::UInt8},
                                                           {"short", ElementType::Int16},
                                                           {"short int", ElementType::Int16},
                                                           {"signed short", ElementType::Int16},
                                                           {"signed short int", ElementType::Int16},
                                                           {"int16", ElementType::Int16},
                                                           {"int16_t", ElementType::Int16},
                                                           {"ushort", ElementType::UInt16},
                                                           {"unsigned short", ElementType::UInt16},
                                                           {"unsigned short int", ElementType::UInt16},
                                                           {"uint16", ElementType::UInt16},
                                                           {"uint16_t", ElementType::UInt16},
                                                           {"int", ElementType::Int32},
                                                           {"signed int", ElementType::Int32},
                                                           {"int32", ElementType::Int32},
                                                           {"int32_t", ElementType::Int32},
                                                           {"uint", ElementType::UInt32},
                                                           {"unsigned int", ElementType::UInt32},
                                                           {"uint32", ElementType::UInt32},
                                                           {"uint32_t", ElementType::UInt32},
                                                           {"longlong", ElementType::Int64},
                                                           {"long long", ElementType::Int64},
                                                           {"long long int", ElementType::Int64},
                                                           {"signed long long", ElementType::Int64},
                                                           {"signed long long int", ElementType::Int64},
                                                           {"int64", ElementType::Int64},
                                                           {"int64_t", ElementType::Int64},
                                                           {"ulonglong", ElementType::UInt64},
                                                           {"unsigned long long", ElementType::UInt64},
                                                           {"unsigned long long int", ElementType::UInt64},
                                                           {"uint64", ElementType::UInt64},
                                                           {"uint64_t", ElementType::UInt64},
                                                           {"float", ElementType::Float32},
                                                           {"double", ElementType::Float64}};
  const auto it = types.find(name);
  if (it == types.end())
    fail(path, "field 'type': unsupported NRRD type '" + name +
                   "' (8- to 64-bit integers, float and double are; block is not)");
  return it->second;
}

double parseNumber(const std::string& path, const std::string& field, const std::string& text) {
  return parseNumberField(path, "field '" + field + "'", text);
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

constexpr long kMaxDataFiles = 1000000;

// The "data file" format must hold exactly one integer conversion (%d, %03d, %i, %u): it
// is handed to snprintf, and anything else there would read arguments that do not exist.
std::string checkedNumberFormat(const std::string& path, const std::string& format) {
  int conversions = 0;
  for (std::size_t i = 0; i < format.size(); ++i) {
    if (format[i] != '%') continue;
    if (i + 1 < format.size() && format[i + 1] == '%') {
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    while (j < format.size() && std::isdigit(static_cast<unsigned char>(format[j]))) ++j;
    if (j >= format.size() || (format[j] != 'd' && format[j] != 'i' && format[j] != 'u') || j - i > 4)
      fail(path, "field 'data file': '" + format + "' must hold one %d-style number (%d, %03d, %i or %u)");
    ++conversions;
    i = j;
  }
  if (conversions != 1) fail(path, "field 'data file': '" + format + "' must hold exactly one %d-style number");
  return format;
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
    const std::string format = checkedNumberFormat(path, parts[0]);
    auto integer = [&](const std::string& word) {
      return static_cast<long>(parseIntegerField(path, "field 'data file'", word, -1000000000, 1000000000));
    };
    const long min = integer(parts[1]), max = integer(parts[2]), step = integer(parts[3]);
    if (step == 0 || (max - min) / step < 0 || (max - min) / step >= kMaxDataFiles)
      fail(path, "field 'data file': bad range in '" + it->second + "' (at most " + std::to_string(kMaxDataFiles) +
                     " files)");
    for (long i = min; step > 0 ? i <= max : i >= max; i += step) {
      char name[4096];
      std::snprintf(name, sizeof name, format.c_str(), static_cast<int>(i));
      files.push_back(joinPath(dir, name));
    }
  } else {
    files.push_back(joinPath(dir, it->second));
  }
  return files;
}

// Axis kinds that sample space; any other kind on the first axis makes it a component axis.
bool isSpatialKind(const std::string& kind) {
  return kind == "domain" || kind == "space" || kind == "time" || kind == "???" || kind == "none";
}

// The header read: the data's layout plus what the raw-layout form cannot say.
struct NrrdData {
  RawLayout raw;  // raw.type is meaningful only when `stored` is set
  std::string encoding;
  ElementType element = ElementType::UInt8;
  int components = 1;
  bool stored = false;             // one component of a type vl3 stores: read as a raw layout, by region
  std::array<bool, 3> reversed{};  // axes whose space direction points backwards
  bool oblique = false;            // rendered in the image's own axes
  bool anyReversed() const { return reversed[0] || reversed[1] || reversed[2]; }
};

class NrrdLoader final : public Loader {
 public:
  std::string name() const override { return "nrrd"; }
  std::vector<std::string> extensions() const override { return {".nrrd", ".nhdr"}; }
  bool sniff(std::span<const std::byte> head) const override {
    return head.size() >= 7 && std::memcmp(head.data(), "NRRD000", 7) == 0;
  }

  Volume load(const std::string& path, const LoadOptions& options) const override {
    const NrrdData data = parse(path, options);
    Volume volume = read(path, options, data);
    for (int a = 0; a < 3; ++a)
      if (data.reversed[static_cast<std::size_t>(a)]) reverseAxis(volume, a);
    if (options.origin) volume.geometry().origin = *options.origin;
    return volume;
  }

  Volume read(const std::string& path, const LoadOptions& options, const NrrdData& data) const {
    const RawLayout& raw = data.raw;
    if (data.stored && data.encoding == "raw") return readRaw(raw);
    const ComponentChoice choice = parseComponentChoice(options.component, data.components, path);
    // The payload's size (overflow-checked in parse) is checked against the files before the
    // volume is allocated.
    const std::int64_t payload = raw.geometry.dims.x * raw.geometry.dims.y * raw.geometry.dims.z * data.components *
                                 static_cast<std::int64_t>(elementSize(data.element));
    if (data.encoding == "gzip")
      checkCompressedCanHold(bytesInFiles(raw.files, raw.offset), payload, path);
    else
      checkVoxelFiles(raw.files, raw.offset, payload, raw.what);
    ArrayDecoder decoder(raw.geometry, data.element, raw.endian, data.components, choice, raw.what);
    const auto sink = [&](std::span<const std::byte> piece) { decoder.bytes(piece); };
    if (data.encoding == "gzip") {
      inflateFiles(raw.files, raw.offset, decoder.bytesExpected(), sink, path);
    } else {
      const auto starts = checkVoxelFiles(raw.files, raw.offset, decoder.bytesExpected(), raw.what);
      const std::int64_t perFile = decoder.bytesExpected() / static_cast<std::int64_t>(raw.files.size());
      for (std::size_t i = 0; i < raw.files.size(); ++i) {
        FileReader reader(raw.files[i]);
        reader.seek(starts[i]);
        reader.stream(perFile, sink, "voxel data");
      }
    }
    return decoder.finish();
  }
  FileDescription describe(const std::string& path, const LoadOptions& options) const override {
    const NrrdData data = parse(path, options);
    FileDescription description;
    description.notes.push_back("encoding " + data.encoding + ", " + std::to_string(data.raw.files.size()) +
                                " data file(s), " + (data.raw.endian == Endian::Big ? "big" : "little") + " endian");
    if (data.oblique) description.notes.push_back("oblique space directions: rendered in the image's own axes");
    for (int a = 0; a < 3; ++a)
      if (data.reversed[static_cast<std::size_t>(a)])
        description.notes.push_back("space direction of axis " + std::to_string(a) +
                                    " points backwards: voxels reordered");
    if (data.components > 1) {
      const auto choice = parseComponentChoice(options.component, data.components, path);
      description.notes.push_back("leading axis of " + std::to_string(data.components) + " components read as " +
                                  describeChoice(choice, data.components));
    }
    return description;
  }
  std::optional<VolumeInfo> probe(const std::string& path, const LoadOptions& options) const override {
    const NrrdData data = parse(path, options);
    const RawLayout& raw = data.raw;
    if (data.encoding != "raw" || !data.stored || data.anyReversed()) return std::nullopt;
    checkVoxelFiles(raw.files, raw.offset, checkedByteCount(raw.geometry.dims, raw.type, raw.what), raw.what);
    return VolumeInfo{raw.geometry, raw.type};
  }
  Volume loadRegion(const std::string& path, const LoadOptions& options, const Index3& lo,
                    const Index3& hi) const override {
    return readRawRegion(parse(path, options).raw, lo, hi);
  }

 private:
  // Which axis, if any, holds components: a non-spatial first kind, else a 4-axis file, else
  // a first "space directions" entry of none, else (old files without kinds, such as colour
  // images) a first axis of at most 4 samples beside axes of 16 or more. Other axes must be spatial.
  static bool hasComponentAxis(const std::string& path, const Header& header, int dimension,
                               const std::vector<std::string>& sizes) {
    if (header.fields.count("kinds")) {
      const auto kinds = splitWords(header.fields.at("kinds"));
      if (static_cast<int>(kinds.size()) != dimension)
        fail(path, "field 'kinds' lists " + std::to_string(kinds.size()) + " kinds for dimension " +
                       std::to_string(dimension));
      for (std::size_t a = 1; a < kinds.size(); ++a)
        if (!isSpatialKind(kinds[a]))
          fail(path, "field 'kinds': axis " + std::to_string(a) + " has kind '" + kinds[a] +
                         "'; only the first axis may hold components");
      return !isSpatialKind(kinds[0]);
    }
    if (dimension == 4) return true;
    if (header.fields.count("space directions"))
      return splitWords(header.fields.at("space directions")).front() == "none";
    auto size = [&](std::size_t a) { return std::atof(sizes[a].c_str()); };
    bool smallFirst = size(0) >= 2 && size(0) <= 4;
    for (std::size_t a = 1; a < sizes.size(); ++a) smallFirst = smallFirst && size(a) >= 16;
    return smallFirst && !header.fields.count("spacings");
  }

  // Space directions: lengths are the spacings. Axis-aligned ones that point backwards are
  // reversed after reading (no mirror image); oblique or permuted ones are rendered in the
  // image's own axes, with the last one reversed when they form a left-handed frame.
  static void orient(NrrdData& data, Geometry& geometry, const std::vector<glm::dvec3>& directions, int axes) {
    std::array<glm::dvec3, 3> unit{glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0), glm::dvec3(0, 0, 1)};
    bool aligned = true;
    for (int a = 0; a < axes && a < static_cast<int>(directions.size()); ++a) {
      const glm::dvec3 d = directions[static_cast<std::size_t>(a)];
      geometry.spacing[a] = glm::length(d);
      if (!(geometry.spacing[a] > 0.0)) return;  // refused by the spacing check
      unit[static_cast<std::size_t>(a)] = d / geometry.spacing[a];
      for (int b = 0; b < 3; ++b)
        if (b != a && std::abs(unit[static_cast<std::size_t>(a)][b]) > 1e-6) aligned = false;
    }
    if (aligned) {
      for (int a = 0; a < 3; ++a) data.reversed[static_cast<std::size_t>(a)] = unit[static_cast<std::size_t>(a)][a] < 0;
      return;
    }
    data.oblique = true;
    const glm::dvec3 o = geometry.origin;
    geometry.origin = {glm::dot(o, unit[0]), glm::dot(o, unit[1]), glm::dot(o, unit[2])};
    if (glm::dot(glm::cross(unit[0], unit[1]), unit[2]) < 0) {
      geometry.origin.z = -geometry.origin.z;
      data.reversed[2] = true;
    }
  }

  NrrdData parse(const std::string& path, const LoadOptions& options) const {
    const std::int64_t size = fileSize(path);
    const auto headBytes = readFileBytes(path, 0, std::min<std::int64_t>(size, 1 << 20));
    const Header header =
        parseHeader(path, std::string(reinterpret_cast<const char*>(headBytes.data()), headBytes.size()));
    auto field = [&](const std::string& key) -> std::string {
      const auto it = header.fields.find(key);
      if (it == header.fields.end()) fail(path, "missing required field '" + key + "'");
      return it->second;
    };
    NrrdData data;
    data.element = parseType(path, field("type"));
    const int dimension = static_cast<int>(parseIntegerField(path, "field 'dimension'", field("dimension"), 1, 16));
    const auto sizeWords = splitWords(field("sizes"));
    if (static_cast<int>(sizeWords.size()) != dimension)
      fail(path, "field 'sizes' lists " + std::to_string(sizeWords.size()) + " sizes for dimension " +
                     std::to_string(dimension));
    if (dimension < 2 || dimension > 4)
      fail(path, "field 'dimension' is " + std::to_string(dimension) +
                     "; vl3 reads 2D or 3D NRRDs, with an optional leading component axis");
    const bool componentAxis = hasComponentAxis(path, header, dimension, sizeWords);
    const int first = componentAxis ? 1 : 0;
    if (dimension - first > 3 || dimension - first < 2)
      fail(path, "field 'dimension' is " + std::to_string(dimension) + " with" + (componentAxis ? "" : "out") +
                     " a component axis: " + std::to_string(dimension - first) + " spatial axes, vl3 reads 2 or 3");
    auto axisSize = [&](int a) {
      const auto& word = sizeWords[static_cast<std::size_t>(a)];
      return parseIntegerField(path, "field 'sizes'", word, -(1LL << 50), 1LL << 50);
    };
    if (componentAxis) {
      const std::int64_t components = axisSize(0);
      if (components < 1 || components > 64)
        fail(path, "field 'sizes': the component axis has " + sizeWords[0] + " entries (1 to 64 are allowed)");
      data.components = static_cast<int>(components);
    }
    Geometry geometry;
    geometry.dims = Index3(1);
    for (int a = first; a < dimension; ++a) geometry.dims[a - first] = axisSize(a);
    if (header.fields.count("spacings")) {
      const auto words = splitWords(header.fields.at("spacings"));
      for (int a = first; a < dimension && a < static_cast<int>(words.size()); ++a)
        if (words[static_cast<std::size_t>(a)] != "nan")
          geometry.spacing[a - first] = parseNumber(path, "spacings", words[static_cast<std::size_t>(a)]);
    }
    if (header.fields.count("space origin")) {
      const auto origin = parseVectors(path, "space origin", header.fields.at("space origin"));
      if (!origin.empty()) geometry.origin = origin.front();
    }
    if (header.fields.count("space directions")) {
      // "none" entries (the component axis) are skipped by parseVectors.
      const auto directions = parseVectors(path, "space directions", header.fields.at("space directions"));
      orient(data, geometry, directions, dimension - first);
    }
    for (int a = 0; a < 3; ++a)
      if (!(geometry.spacing[a] > 0.0) || !std::isfinite(geometry.spacing[a]))
        fail(path, "field 'spacings': spacing must be positive and finite on every axis");
    if (options.spacing) geometry.spacing = *options.spacing;
    if (options.origin) geometry.origin = *options.origin;

    const auto storedType = data.components == 1 ? decodedVoxelType(data.element, {}, 1) : VoxelType::Float64;
    data.stored = data.components == 1 && elementTypeOf(storedType) == data.element;
    // The byte count of the whole payload, checked for overflow before anything is read.
    checkedByteCount(geometry.dims * Index3(data.components, 1, 1), data.stored ? storedType : VoxelType::Float64,
                     path + ": field 'sizes'");
    RawLayout& raw = data.raw;
    raw.geometry = geometry;
    raw.type = storedType;
    raw.files = dataFiles(path, header, raw.offset);
    if (header.fields.count("byte skip")) {
      raw.offset = parseIntegerField(path, "field 'byte skip'", header.fields.at("byte skip"), -1, 1LL << 50);
    }
    data.encoding = header.fields.count("encoding") ? header.fields.at("encoding") : "raw";
    if (data.encoding == "gz") data.encoding = "gzip";
    if (data.encoding != "raw" && data.encoding != "gzip")
      fail(path, "field 'encoding': '" + data.encoding + "' is not supported (raw and gzip are)");
    if (data.encoding == "gzip" && raw.offset < 0)
      fail(path, "field 'byte skip': -1 is not allowed with gzip encoding");
    const std::string endian = header.fields.count("endian") ? header.fields.at("endian") : "little";
    const auto parsedEndian = parseEndian(endian);
    if (!parsedEndian && elementSize(data.element) > 1)
      fail(path, "field 'endian': '" + endian + "' (expected little or big)");
    raw.endian = parsedEndian.value_or(Endian::Little);
    raw.what = path + " (field 'sizes' and 'type')";
    return data;
  }
};

}  // namespace

void registerNrrdLoader(LoaderRegistry& registry) {
  registry.addType<NrrdLoader>("nrrd", 0,
                               "NRRD attached/detached headers (.nrrd, .nhdr), raw or gzip, multi-file data");
}

}  // namespace vl3
