// Legacy VTK loader: STRUCTURED_POINTS in ASCII or BINARY (big-endian), point or cell data,
// every attribute kind located so that any array can be chosen by name and others skipped.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/loaders/array_decoding.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

constexpr std::string_view kMagic = "# vtk DataFile Version";

struct LegacyArray {
  ArrayInfo info;
  std::string kind;  // SCALARS, VECTORS, FIELD, ...
  ElementType element = ElementType::Float32;
  std::int64_t tuples = 0;
  std::int64_t offset = 0;  // where the values start
  bool unitBytes = false;   // COLOR_SCALARS in BINARY: unsigned char scaled to [0,1]
};

struct LegacyFile {
  bool binary = false;
  std::optional<Index3> dims;
  glm::dvec3 spacing{1.0}, origin{0.0};
  std::vector<LegacyArray> arrays;
};

std::string upper(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return text;
}

ElementType parseVtkType(const std::string& path, const std::string& name) {
  static const std::map<std::string, ElementType> types = {{"unsigned_char", ElementType::UInt8},
                                                           {"char", ElementType::Int8},
                                                           {"signed_char", ElementType::Int8},
                                                           {"unsigned_short", ElementType::UInt16},
                                                           {"short", ElementType::Int16},
                                                           {"unsigned_int", ElementType::UInt32},
                                                           {"int", ElementType::Int32},
                                                           {"unsigned_long", ElementType::UInt64},
                                                           {"long", ElementType::Int64},
                                                           {"vtktypeint64", ElementType::Int64},
                                                           {"vtktypeuint64", ElementType::UInt64},
                                                           {"vtkidtype", ElementType::Int64},
                                                           {"float", ElementType::Float32},
                                                           {"double", ElementType::Float64}};
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const auto it = types.find(lower);
  if (it == types.end())
    fail(path, "data type '" + name +
                   "' is not supported (unsigned_char, char, short, int, long, float, double and "
                   "their unsigned forms are; bit is not)");
  return it->second;
}

std::int64_t parseCount(const std::string& path, const std::string& keyword, const std::string& word,
                        std::int64_t minimum) {
  return parseIntegerField(path, keyword, word, minimum, 1LL << 50);
}

// VTK 5.1 writes spaces in names as %20 and so on.
std::string decodeName(const std::string& name) {
  std::string out;
  for (std::size_t i = 0; i < name.size(); ++i) {
    if (name[i] == '%' && i + 2 < name.size() && std::isxdigit(static_cast<unsigned char>(name[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(name[i + 2]))) {
      out.push_back(static_cast<char>(std::stoi(name.substr(i + 1, 2), nullptr, 16)));
      i += 2;
    } else {
      out.push_back(name[i]);
    }
  }
  return out;
}

class LegacyParser {
 public:
  explicit LegacyParser(const std::string& path) : path_(path), in_(path) {}

  LegacyFile parse() {
    std::string line;
    if (!in_.readLine(line) || line.rfind(kMagic, 0) != 0)
      fail(path_, "not a legacy VTK file (the first line must start with '# vtk DataFile Version')");
    if (!in_.readLine(line)) fail(path_, "file ends after the first line (expected a title line)");
    const std::string format = upper(trim(nextLine("the ASCII or BINARY line")));
    if (format != "ASCII" && format != "BINARY")
      fail(path_, "the third line must be ASCII or BINARY, not '" + format + "'");
    file_.binary = format == "BINARY";
    std::vector<std::string> words;
    while (nextWords(words)) handle(words);
    if (!sawDataset_) fail(path_, "no DATASET line");
    return file_;
  }

 private:
  // The next line that is not blank or a comment; false at the end of the file.
  bool nextWords(std::vector<std::string>& words) {
    std::string line;
    while (in_.readLine(line)) {
      const std::string text = trim(line);
      if (text.empty() || text[0] == '#') continue;
      words = splitWords(text);
      if (!words.empty()) return true;  // a line of other white space (\v, \f) is blank too
    }
    return false;
  }
  std::string nextLine(const std::string& what) {
    std::vector<std::string> words;
    if (!nextWords(words)) fail(path_, "file ends where " + what + " was expected");
    std::string joined;
    for (const auto& w : words) joined += (joined.empty() ? "" : " ") + w;
    return joined;
  }
  void need(const std::vector<std::string>& words, std::size_t count, const std::string& form) const {
    if (words.size() < count) fail(path_, "'" + words[0] + "' line needs the form '" + form + "'");
  }
  glm::dvec3 vector3(const std::vector<std::string>& words) const {
    need(words, 4, words[0] + " X Y Z");
    return {parseNumberField(path_, words[0], words[1]), parseNumberField(path_, words[0], words[2]),
            parseNumberField(path_, words[0], words[3])};
  }

  void handle(const std::vector<std::string>& words) {
    const std::string keyword = upper(words[0]);
    if (keyword == "DATASET") {
      need(words, 2, "DATASET STRUCTURED_POINTS");
      const std::string type = upper(words[1]);
      if (type != "STRUCTURED_POINTS")
        fail(path_, "DATASET " + words[1] +
                        " is not supported: vl3 reads regular grids (STRUCTURED_POINTS); resample " +
                        (type == "STRUCTURED_GRID" || type == "RECTILINEAR_GRID" ? "this grid" : "the data") +
                        " onto image data first");
      sawDataset_ = true;
    } else if (keyword == "DIMENSIONS") {
      need(words, 4, "DIMENSIONS NX NY NZ");
      Index3 dims;
      for (int a = 0; a < 3; ++a) dims[a] = parseCount(path_, "DIMENSIONS", words[static_cast<std::size_t>(a) + 1], 1);
      checkedVoxelCount(dims, path_ + ": DIMENSIONS");
      file_.dims = dims;
    } else if (keyword == "SPACING" || keyword == "ASPECT_RATIO") {
      file_.spacing = vector3(words);
      for (int a = 0; a < 3; ++a)
        if (!(file_.spacing[a] > 0.0) || !std::isfinite(file_.spacing[a]))
          fail(path_, keyword + ": spacing must be positive and finite on every axis");
    } else if (keyword == "ORIGIN") {
      file_.origin = vector3(words);
    } else if (keyword == "POINT_DATA" || keyword == "CELL_DATA") {
      need(words, 2, keyword + " N");
      if (!file_.dims) fail(path_, keyword + " before DIMENSIONS");
      association_ = keyword == "POINT_DATA" ? "point" : "cell";
      tuples_ = parseCount(path_, keyword, words[1], 1);
      const Index3 d = *file_.dims;
      const std::int64_t expected = association_ == "point"
                                        ? d.x * d.y * d.z
                                        : std::max<std::int64_t>(1, d.x - 1) * std::max<std::int64_t>(1, d.y - 1) *
                                              std::max<std::int64_t>(1, d.z - 1);
      if (tuples_ != expected)
        fail(path_, keyword + " " + words[1] + " disagrees with DIMENSIONS " + std::to_string(d.x) + " " +
                        std::to_string(d.y) + " " + std::to_string(d.z) + " (" + std::to_string(expected) + " " +
                        association_ + "s)");
    } else if (keyword == "SCALARS") {
      need(words, 3, "SCALARS NAME TYPE [COMPONENTS]");
      const int components =
          words.size() > 3 ? static_cast<int>(parseIntegerField(path_, "SCALARS", words[3], 1, 64)) : 1;
      if (components > 4) fail(path_, "SCALARS " + words[1] + ": " + words[3] + " components (1 to 4 are allowed)");
      // A LOOKUP_TABLE line usually follows; when it does not, the values start here.
      const std::int64_t before = in_.position();
      std::vector<std::string> next;
      if (!nextWords(next) || upper(next[0]) != "LOOKUP_TABLE") in_.seek(before);
      addArray("SCALARS", words[1], parseVtkType(path_, words[2]), components);
    } else if (keyword == "COLOR_SCALARS") {
      need(words, 3, "COLOR_SCALARS NAME N");
      const int components = static_cast<int>(parseIntegerField(path_, "COLOR_SCALARS", words[2], 1, 64));
      if (components > 4) fail(path_, "COLOR_SCALARS: " + words[2] + " components (1 to 4 are allowed)");
      addArray("COLOR_SCALARS", words[1], file_.binary ? ElementType::UInt8 : ElementType::Float32, components);
      file_.arrays.back().unitBytes = file_.binary;
    } else if (keyword == "VECTORS" || keyword == "NORMALS") {
      need(words, 3, keyword + " NAME TYPE");
      addArray(keyword, words[1], parseVtkType(path_, words[2]), 3);
    } else if (keyword == "TENSORS" || keyword == "TENSORS6") {
      need(words, 3, keyword + " NAME TYPE");
      addArray(keyword, words[1], parseVtkType(path_, words[2]), keyword == "TENSORS" ? 9 : 6);
    } else if (keyword == "TEXTURE_COORDINATES") {
      need(words, 4, "TEXTURE_COORDINATES NAME DIM TYPE");
      const int components = static_cast<int>(parseIntegerField(path_, keyword, words[2], 1, 64));
      if (components > 3) fail(path_, "TEXTURE_COORDINATES: dimension " + words[2] + " (1 to 3 are allowed)");
      addArray(keyword, words[1], parseVtkType(path_, words[3]), components);
    } else if (keyword == "LOOKUP_TABLE") {
      // A table of its own: N RGBA entries, bytes in BINARY, floats in ASCII.
      need(words, 3, "LOOKUP_TABLE NAME N");
      const std::int64_t entries = parseCount(path_, keyword, words[2], 1);
      skipValues(entries * 4, file_.binary ? 1 : 0, "LOOKUP_TABLE " + words[1]);
    } else if (keyword == "FIELD") {
      need(words, 3, "FIELD NAME N");
      const std::int64_t count = parseCount(path_, "FIELD", words[2], 0);
      for (std::int64_t i = 0; i < count; ++i) {
        std::vector<std::string> array;
        if (!nextWords(array)) fail(path_, "FIELD " + words[1] + ": file ends before array " + std::to_string(i + 1));
        if (array.size() < 4) fail(path_, "FIELD " + words[1] + ": array line needs 'NAME COMPONENTS TUPLES TYPE'");
        const int components = static_cast<int>(parseIntegerField(path_, "FIELD array " + array[0], array[1], 1, 64));
        if (components > 64) fail(path_, "FIELD array " + array[0] + ": " + array[1] + " components (at most 64)");
        const std::int64_t tuples = parseCount(path_, "FIELD array " + array[0], array[2], 1);
        addArray("FIELD", array[0], parseVtkType(path_, array[3]), components, tuples);
        skipMetadata();
      }
    } else if (keyword == "METADATA") {
      skipMetadataBody();
    } else {
      fail(path_, "unknown keyword '" + words[0] + "' at byte " + std::to_string(in_.position()));
    }
  }

  void addArray(const std::string& kind, const std::string& name, ElementType element, int components,
                std::int64_t tuples = -1) {
    if (tuples_ == 0 && tuples < 0) fail(path_, kind + " " + name + " before POINT_DATA or CELL_DATA");
    LegacyArray array;
    array.kind = kind;
    array.info.name = decodeName(name);
    array.info.association = association_.empty() ? "field" : association_;
    array.info.type = elementTypeName(element);
    array.info.components = components;
    array.element = element;
    array.tuples = tuples < 0 ? tuples_ : tuples;
    array.offset = in_.position();
    skipValues(array.tuples * components, file_.binary ? static_cast<int>(elementSize(element)) : 0,
               kind + " " + array.info.name);
    file_.arrays.push_back(array);
    if (kind != "FIELD") skipMetadata();
  }

  // Steps over `count` values: bytes of `size` each in BINARY (size > 0), or text tokens.
  void skipValues(std::int64_t count, int size, const std::string& what) {
    if (size > 0) {
      in_.skip(count * size, what + " (" + std::to_string(count) + " values)");
      return;
    }
    std::string token;
    for (std::int64_t i = 0; i < count; ++i)
      if (!in_.readToken(token))
        fail(path_, "file ends after " + std::to_string(i) + " of the " + std::to_string(count) + " values of " + what);
  }

  // VTK 5.1 may follow an array with a METADATA block that ends at a blank line.
  void skipMetadata() {
    const std::int64_t before = in_.position();
    std::vector<std::string> words;
    if (nextWords(words) && upper(words[0]) == "METADATA") {
      skipMetadataBody();
      return;
    }
    in_.seek(before);
  }
  void skipMetadataBody() {
    std::string line;
    while (in_.readLine(line) && !trim(line).empty()) {
    }
  }

  std::string path_;
  FileReader in_;
  LegacyFile file_;
  bool sawDataset_ = false;
  std::string association_;
  std::int64_t tuples_ = 0;
};

const LegacyArray& chooseArray(const std::string& path, const LegacyFile& file, const std::string& wanted) {
  const LegacyArray* found = nullptr;
  for (const auto& array : file.arrays) {
    if (array.info.association == "field") continue;
    if (wanted.empty() ? array.kind == "SCALARS" : array.info.name == wanted) {
      found = &array;
      break;
    }
  }
  if (!found && wanted.empty()) {
    for (const auto& array : file.arrays)
      if (array.info.association != "field") {
        found = &array;
        break;
      }
  }
  if (!found) {
    std::string names;
    for (const auto& array : file.arrays)
      if (array.info.association != "field") names += (names.empty() ? "" : ", ") + array.info.name;
    if (wanted.empty()) fail(path, "holds no point or cell data array");
    fail(path, "no point or cell array named '" + wanted + "' (arrays: " + (names.empty() ? "none" : names) + ")");
  }
  if (found->tuples == 0) fail(path, "array '" + found->info.name + "' is empty");
  return *found;
}

Geometry arrayGeometry(const LegacyFile& file, const LegacyArray& array, const LoadOptions& options) {
  Geometry geometry;
  geometry.dims = *file.dims;
  geometry.spacing = file.spacing;
  geometry.origin = file.origin;
  if (array.info.association == "cell") geometry = cellCentredGeometry(geometry);
  if (options.spacing) geometry.spacing = *options.spacing;
  if (options.origin) geometry.origin = *options.origin;
  return geometry;
}

class VtkLegacyLoader final : public Loader {
 public:
  std::string name() const override { return "vtk"; }
  std::vector<std::string> extensions() const override { return {".vtk"}; }
  bool sniff(std::span<const std::byte> head) const override {
    return head.size() >= kMagic.size() && std::memcmp(head.data(), kMagic.data(), kMagic.size()) == 0;
  }

  Volume load(const std::string& path, const LoadOptions& options) const override {
    const LegacyFile file = LegacyParser(path).parse();
    if (!file.dims) fail(path, "no DIMENSIONS line");
    const LegacyArray& array = chooseArray(path, file, options.array);
    const std::string what = path + ": " + array.kind + " " + array.info.name;
    const auto choice = parseComponentChoice(options.component, array.info.components, what);
    ArrayDecoder decoder(arrayGeometry(file, array, options), array.element, Endian::Big, array.info.components, choice,
                         what);
    FileReader in(path);
    in.seek(array.offset);
    if (file.binary) {
      in.stream(
          decoder.bytesExpected(), [&](std::span<const std::byte> piece) { decoder.bytes(piece); }, what);
    } else {
      std::string token;
      while (!decoder.full() && in.readToken(token)) decoder.number(parseNumberField(what, "value", token));
    }
    return decoder.finish();
  }

  FileDescription describe(const std::string& path, const LoadOptions& options) const override {
    const LegacyFile file = LegacyParser(path).parse();
    FileDescription description;
    for (const auto& array : file.arrays) description.arrays.push_back(array.info);
    if (!file.dims) return description;
    const LegacyArray& array = chooseArray(path, file, options.array);
    chooseArray(description, array.info, options.component, path);
    description.notes.push_back(std::string(file.binary ? "BINARY (big-endian)" : "ASCII") + " STRUCTURED_POINTS");
    return description;
  }
};

}  // namespace

void registerVtkLegacyLoader(LoaderRegistry& registry) {
  registry.addType<VtkLegacyLoader>("vtk", 0, "legacy VTK STRUCTURED_POINTS (.vtk), ASCII or BINARY, point/cell data");
}

}  // namespace vl3
