// Loader 'voreen': Voreen .vvd headers (XML naming a raw file, its format and dimensions, with
// spacing and offset as meta items), as Voreen and simulation codes such as OpenLB write them.
#include <sstream>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/loaders/raw_layout.hpp"
#include "vl3/loaders/xml_elements.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

constexpr std::int64_t kLargestHeader = std::int64_t{16} << 20;

// What the elements of the first <Volume> say; later volumes are counted, not read.
struct VvdHeader {
  int volumes = 0;
  bool sawRoot = false, sawRawData = false;
  std::string file, format;
  Index3 dims{0};
  glm::dvec3 spacing{1.0}, offset{0.0};
  std::string metaItem;  // the <MetaItem> whose <value> comes next
};

glm::dvec3 xyzNumbers(const std::string& path, const XmlAttributes& values, const std::string& element) {
  glm::dvec3 v;
  for (int a = 0; a < 3; ++a) {
    const std::string key(1, "xyz"[a]);
    v[a] = parseNumberField(path, "<" + element + "> " + key, xmlAttribute(path, values, key, element));
  }
  return v;
}

void readElement(const std::string& path, VvdHeader& h, const std::string& name, const XmlAttributes& values) {
  if (name == "VoreenData") h.sawRoot = true;
  if (name == "Volume") ++h.volumes;
  if (h.volumes != 1) return;
  if (name == "RawData" && !h.sawRawData) {
    h.sawRawData = true;
    h.file = xmlAttribute(path, values, "filename", name);
    h.format = xmlAttribute(path, values, "format", name);
    for (int a = 0; a < 3; ++a) {
      const std::string key(1, "xyz"[a]);
      h.dims[a] =
          parseIntegerField(path, "<RawData> " + key, xmlAttribute(path, values, key, name), 1, std::int64_t{1} << 40);
    }
  } else if (name == "MetaItem") {
    h.metaItem = values.count("name") ? values.at("name") : "";
  } else if (name == "value" && (h.metaItem == "Spacing" || h.metaItem == "Offset")) {
    const glm::dvec3 v = xyzNumbers(path, values, "MetaItem name=\"" + h.metaItem + "\"> <value");
    (h.metaItem == "Spacing" ? h.spacing : h.offset) = v;
    h.metaItem.clear();
  }
}

RawLayout parseHeader(const std::string& path, const LoadOptions& options, int* volumes = nullptr) {
  VvdHeader h;
  scanXmlElements(path, kLargestHeader, "a Voreen .vvd header",
                  [&](const std::string& name, const XmlAttributes& values) { readElement(path, h, name, values); });
  if (!h.sawRoot) fail(path, "has no <VoreenData> element; not a Voreen .vvd header");
  if (!h.sawRawData) fail(path, "has no <Volume> with a <RawData filename=... format=... x= y= z=> element");
  const auto type = parseVoxelType(h.format);
  if (!type)
    fail(path, "<RawData> format '" + h.format + "' is not a scalar format vl3 reads (" + voxelTypeNames() + ")");
  for (int a = 0; a < 3; ++a)
    if (!(h.spacing[a] > 0.0)) fail(path, "the Spacing meta item must be positive on every axis");
  RawLayout raw;
  raw.what = path;
  raw.type = *type;
  raw.geometry.dims = h.dims;
  raw.geometry.spacing = options.spacing.value_or(h.spacing);
  raw.geometry.origin = options.origin.value_or(h.offset);
  checkedByteCount(raw.geometry.dims, raw.type, path + ": <RawData> x, y, z");
  raw.files = {joinPath(directoryOf(path), h.file)};
  if (volumes) *volumes = h.volumes;
  return raw;
}

class VoreenLoader final : public RawLayoutLoader {
 public:
  std::string name() const override { return "voreen"; }
  std::vector<std::string> extensions() const override { return {".vvd"}; }

  FileDescription describe(const std::string& path, const LoadOptions& options) const override {
    int volumes = 0;
    const RawLayout raw = parseHeader(path, options, &volumes);
    FileDescription description;
    std::ostringstream note;
    note << "Voreen header: voxels in " << raw.files.front() << ", little-endian; origin is the Offset meta item";
    if (volumes > 1) note << "; the first of " << volumes << " volumes";
    description.notes.push_back(note.str());
    return description;
  }

 protected:
  RawLayout layout(const std::string& path, const LoadOptions& options) const override {
    return parseHeader(path, options);
  }
};

}  // namespace

void registerVoreenLoader(LoaderRegistry& registry) {
  registry.addType<VoreenLoader>("voreen", 0, "Voreen .vvd headers (XML: RawData file, format, dims; Spacing, Offset)");
}

}  // namespace vl3
