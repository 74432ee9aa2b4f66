// VTK XML ImageData (.vti) loader: expat reads the XML up to the appended data (which may be
// raw binary, not XML) and records where each array lives; the chosen one is then decoded.
#include <expat.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>

#include "vl3/error.hpp"
#include "vl3/registry.hpp"
#include "vti_arrays.hpp"
#include "vti_file.hpp"

namespace vl3 {
namespace {

using vti::ArrayLocation;
using vti::Format;

struct XmlArray {
  ArrayInfo info;
  ElementType element = ElementType::Float32;
  Format format = Format::Base64;
  bool appended = false;
  std::int64_t offset = 0;  // appended: from the byte after '_'; inline: the text's first byte
  std::int64_t end = -1;
};

struct VtiFile {
  std::string byteOrder = "LittleEndian";
  bool header64 = false;
  bool compressed = false;
  std::array<std::int64_t, 6> wholeExtent{};
  std::array<std::int64_t, 6> pieceExtent{};
  int pieces = 0;
  glm::dvec3 origin{0.0}, spacing{1.0};
  std::array<double, 9> direction{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::string activePointScalars, activeCellScalars;
  std::vector<XmlArray> arrays;
  std::string appendedEncoding;
  std::int64_t appendedStart = -1;  // the byte after '_'
};

ElementType parseXmlType(const std::string& where, const std::string& name) {
  static const std::map<std::string, ElementType> types = {
      {"Int8", ElementType::Int8},       {"UInt8", ElementType::UInt8},
      {"Int16", ElementType::Int16},     {"UInt16", ElementType::UInt16},
      {"Int32", ElementType::Int32},     {"UInt32", ElementType::UInt32},
      {"Int64", ElementType::Int64},     {"UInt64", ElementType::UInt64},
      {"Float32", ElementType::Float32}, {"Float64", ElementType::Float64},
      {"Char", ElementType::Int8},       {"UnsignedChar", ElementType::UInt8},
      {"Short", ElementType::Int16},     {"UnsignedShort", ElementType::UInt16},
      {"Int", ElementType::Int32},       {"UnsignedInt", ElementType::UInt32},
      {"Float", ElementType::Float32},   {"Double", ElementType::Float64}};
  const auto it = types.find(name);
  if (it == types.end())
    fail(where, "DataArray type '" + name + "' is not supported (Int8 to UInt64, Float32 and Float64 are)");
  return it->second;
}

std::array<std::int64_t, 6> extentOf(const std::string& where, const std::string& attribute, const std::string& text) {
  const auto values = vti::attributeNumbers<6>(where, attribute, text);
  std::array<std::int64_t, 6> extent{};
  for (std::size_t i = 0; i < 6; ++i) {
    if (values[i] != std::floor(values[i]) || std::abs(values[i]) > 1e12)
      fail(where, "attribute " + attribute + ": '" + text + "' must hold integers");
    extent[i] = static_cast<std::int64_t>(values[i]);
  }
  for (std::size_t a = 0; a < 3; ++a)
    if (extent[2 * a + 1] < extent[2 * a])
      fail(where, "attribute " + attribute + "=\"" + text + "\": axis " + std::to_string(a) + " ends before it starts");
  return extent;
}

// Collects what the XML says; stops at <AppendedData>, whose content need not be XML.
class XmlScanner {
 public:
  explicit XmlScanner(const std::string& path) : path_(path), parser_(XML_ParserCreate(nullptr)) {
    if (!parser_) fail(path, "cannot create an XML parser");
    XML_SetUserData(parser_, this);
    XML_SetElementHandler(parser_, &XmlScanner::onStart, &XmlScanner::onEnd);
  }
  ~XmlScanner() { XML_ParserFree(parser_); }
  XmlScanner(const XmlScanner&) = delete;
  XmlScanner& operator=(const XmlScanner&) = delete;

  VtiFile scan() {
    FileReader in(path_);
    std::vector<std::byte> chunk(std::size_t{1} << 16);
    bool stopped = false;
    while (!stopped) {
      const std::size_t got = in.readSome(chunk);
      const auto status =
          XML_Parse(parser_, reinterpret_cast<const char*>(chunk.data()), static_cast<int>(got), got == 0);
      if (!error_.empty()) fail(path_, error_);
      if (status == XML_STATUS_SUSPENDED ||
          (status == XML_STATUS_ERROR && XML_GetErrorCode(parser_) == XML_ERROR_ABORTED))
        stopped = true;
      else if (status == XML_STATUS_ERROR)
        fail(path_, std::string("XML error at line ") + std::to_string(XML_GetCurrentLineNumber(parser_)) + ": " +
                        XML_ErrorString(XML_GetErrorCode(parser_)));
      if (got == 0) break;
    }
    if (!sawImageData_) fail(path_, "no <VTKFile type=\"ImageData\"> with an <ImageData> element");
    if (file_.pieces == 0) fail(path_, "the ImageData has no <Piece>");
    if (file_.appendedStart < 0 &&
        std::any_of(file_.arrays.begin(), file_.arrays.end(), [](const XmlArray& a) { return a.appended; }))
      fail(path_, "arrays refer to appended data, but there is no <AppendedData> element");
    if (file_.appendedStart >= 0) findAppendedMarker(in);
    return file_;
  }

 private:
  static void onStart(void* self, const XML_Char* name, const XML_Char** attributes) {
    auto* scanner = static_cast<XmlScanner*>(self);
    std::map<std::string, std::string> values;
    for (int i = 0; attributes[i]; i += 2) values[attributes[i]] = attributes[i + 1];
    try {
      scanner->start(name, values);
    } catch (const Error& e) {
      scanner->stop(e.what());
    }
  }
  static void onEnd(void* self, const XML_Char* name) {
    auto* scanner = static_cast<XmlScanner*>(self);
    const std::string element = name;
    if (element == "DataArray" && scanner->openArray_) {
      scanner->file_.arrays.back().end = XML_GetCurrentByteIndex(scanner->parser_);
      scanner->openArray_ = false;
    }
    if (element == "PointData" || element == "CellData") scanner->association_.clear();
  }

  void stop(const std::string& message) {
    error_ = message;
    XML_StopParser(parser_, XML_FALSE);
  }

  std::string attribute(const std::map<std::string, std::string>& values, const std::string& name,
                        const std::string& element) const {
    const auto it = values.find(name);
    if (it == values.end()) fail(path_, "<" + element + "> has no " + name + " attribute");
    return it->second;
  }

  void start(const std::string& name, const std::map<std::string, std::string>& values) {
    if (name == "VTKFile") {
      const auto type = values.count("type") ? values.at("type") : "";
      if (type != "ImageData")
        fail(path_, "VTKFile type \"" + type + "\" is not supported: the vti loader reads ImageData only");
      if (values.count("byte_order")) file_.byteOrder = values.at("byte_order");
      if (file_.byteOrder != "LittleEndian" && file_.byteOrder != "BigEndian")
        fail(path_, "byte_order \"" + file_.byteOrder + "\" (expected LittleEndian or BigEndian)");
      const auto header = values.count("header_type") ? values.at("header_type") : "UInt32";
      if (header != "UInt32" && header != "UInt64")
        fail(path_, "header_type \"" + header + "\" (expected UInt32 or UInt64)");
      file_.header64 = header == "UInt64";
      if (values.count("compressor")) {
        const auto& compressor = values.at("compressor");
        if (compressor != "vtkZLibDataCompressor")
          fail(path_, "compressor \"" + compressor +
                          "\" is not supported (vtkZLibDataCompressor is; re-save with "
                          "zlib or no compression)");
        file_.compressed = true;
      }
    } else if (name == "ImageData") {
      sawImageData_ = true;
      file_.wholeExtent = extentOf(path_, "WholeExtent", attribute(values, "WholeExtent", name));
      if (values.count("Origin")) {
        const auto o = vti::attributeNumbers<3>(path_, "Origin", values.at("Origin"));
        file_.origin = {o[0], o[1], o[2]};
      }
      if (values.count("Spacing")) {
        const auto s = vti::attributeNumbers<3>(path_, "Spacing", values.at("Spacing"));
        file_.spacing = {s[0], s[1], s[2]};
        for (int a = 0; a < 3; ++a)
          if (!(file_.spacing[a] > 0.0)) fail(path_, "attribute Spacing: spacing must be positive on every axis");
      }
      if (values.count("Direction"))
        file_.direction = vti::attributeNumbers<9>(path_, "Direction", values.at("Direction"));
    } else if (name == "Piece") {
      if (!sawImageData_) fail(path_, "<Piece> outside <ImageData>");
      if (++file_.pieces > 1)
        fail(path_, "holds more than one <Piece>; vl3 reads single-piece ImageData (merge the pieces first)");
      file_.pieceExtent = extentOf(path_, "Extent", attribute(values, "Extent", name));
    } else if (name == "PointData" || name == "CellData") {
      association_ = name == "PointData" ? "point" : "cell";
      if (values.count("Scalars"))
        (association_ == "point" ? file_.activePointScalars : file_.activeCellScalars) = values.at("Scalars");
    } else if (name == "DataArray" && !association_.empty()) {
      addArray(values);
    } else if (name == "AppendedData") {
      file_.appendedEncoding = values.count("encoding") ? values.at("encoding") : "base64";
      if (file_.appendedEncoding != "raw" && file_.appendedEncoding != "base64")
        fail(path_, "AppendedData encoding \"" + file_.appendedEncoding + "\" (expected raw or base64)");
      file_.appendedStart = XML_GetCurrentByteIndex(parser_) + XML_GetCurrentByteCount(parser_);
      XML_StopParser(parser_, XML_FALSE);
    }
  }

  void addArray(const std::map<std::string, std::string>& values) {
    XmlArray array;
    array.info.name = values.count("Name") ? values.at("Name") : "";
    array.info.association = association_;
    const std::string where = path_ + ": DataArray \"" + array.info.name + "\"";
    array.element = parseXmlType(where, attribute(values, "type", "DataArray"));
    array.info.type = elementTypeName(array.element);
    if (values.count("NumberOfComponents")) {
      const double n = parseNumberField(where, "NumberOfComponents", values.at("NumberOfComponents"));
      if (n != std::floor(n) || n < 1 || n > 64) fail(where, "NumberOfComponents must be 1 to 64");
      array.info.components = static_cast<int>(n);
    }
    const std::string format = values.count("format") ? values.at("format") : "ascii";
    if (format == "appended") {
      array.appended = true;
      const double offset = parseNumberField(where, "offset", attribute(values, "offset", "DataArray"));
      if (offset < 0 || offset != std::floor(offset) || offset > 1e15) fail(where, "offset must be a whole number");
      array.offset = static_cast<std::int64_t>(offset);
    } else if (format == "binary" || format == "ascii") {
      array.format = format == "binary" ? Format::Base64 : Format::Ascii;
      array.offset = XML_GetCurrentByteIndex(parser_) + XML_GetCurrentByteCount(parser_);
      openArray_ = true;
    } else {
      fail(where, "format \"" + format + "\" (expected ascii, binary or appended)");
    }
    file_.arrays.push_back(array);
  }

  // Appended data starts after the '_' that follows the element's opening tag.
  void findAppendedMarker(FileReader& in) {
    in.seek(file_.appendedStart);
    char c = 0;
    while (in.readChar(c) && (c == ' ' || c == '\n' || c == '\r' || c == '\t')) {
    }
    if (c != '_') fail(path_, "<AppendedData> does not begin with the '_' marker");
    file_.appendedStart = in.position();
    for (auto& array : file_.arrays)
      if (array.appended) {
        array.format = file_.appendedEncoding == "raw" ? Format::Raw : Format::Base64;
        array.offset += file_.appendedStart;
        if (array.offset >= in.size())
          fail(path_, "DataArray \"" + array.info.name + "\": appended offset lies past the end of the file");
      }
    // The XML after the appended bytes is never parsed; a file cut short still shows here.
    std::vector<std::byte> tail(static_cast<std::size_t>(std::min<std::int64_t>(in.size(), 64)));
    in.seek(in.size() - static_cast<std::int64_t>(tail.size()));
    in.read(tail, "the end of the file");
    std::string end(reinterpret_cast<const char*>(tail.data()), tail.size());
    end.erase(end.find_last_not_of(" \t\r\n") + 1);
    const std::string closing = "</VTKFile>";
    if (end.size() < closing.size() || end.compare(end.size() - closing.size(), closing.size(), closing) != 0)
      fail(path_, "the file is truncated: it does not end with </VTKFile> after the appended data");
  }

  std::string path_;
  XML_Parser parser_;
  VtiFile file_;
  std::string association_, error_;
  bool sawImageData_ = false, openArray_ = false;
};

const XmlArray& chooseArray(const std::string& path, const VtiFile& file, const std::string& wanted) {
  auto find = [&](const std::string& name, const std::string& association) -> const XmlArray* {
    for (const auto& array : file.arrays)
      if (array.info.name == name && (association.empty() || array.info.association == association)) return &array;
    return nullptr;
  };
  const XmlArray* found = nullptr;
  if (!wanted.empty()) {
    found = find(wanted, "point");
    if (!found) found = find(wanted, "cell");
  } else {
    if (!file.activePointScalars.empty()) found = find(file.activePointScalars, "point");
    if (!found && !file.activeCellScalars.empty()) found = find(file.activeCellScalars, "cell");
    if (!found && !file.arrays.empty()) found = &file.arrays.front();
  }
  if (!found) {
    std::string names;
    for (const auto& array : file.arrays) names += (names.empty() ? "" : ", ") + array.info.name;
    if (wanted.empty()) fail(path, "holds no point or cell data array");
    fail(path, "no DataArray named '" + wanted + "' (arrays: " + (names.empty() ? "none" : names) + ")");
  }
  return *found;
}

// The axes the Direction matrix flips (-1 on the diagonal); anything but a diagonal of +-1 is refused.
std::array<bool, 3> flippedAxes(const std::string& path, const VtiFile& file) {
  std::array<bool, 3> flips{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      const double v = file.direction[static_cast<std::size_t>(3 * r + c)];
      const bool ok = r == c ? std::abs(std::abs(v) - 1.0) < 1e-9 : std::abs(v) < 1e-9;
      if (!ok) {
        std::ostringstream text;
        for (double d : file.direction) text << d << " ";
        fail(path, "Direction=\"" + trim(text.str()) +
                       "\" is not axis-aligned: vl3 renders grids aligned with the world axes and does not resample "
                       "(resample the image onto an axis-aligned grid first)");
      }
      if (r == c) flips[static_cast<std::size_t>(r)] = v < 0;
    }
  return flips;
}

Geometry pointGeometry(const VtiFile& file) {
  Geometry g;
  for (int a = 0; a < 3; ++a) {
    g.dims[a] =
        file.wholeExtent[static_cast<std::size_t>(2 * a + 1)] - file.wholeExtent[static_cast<std::size_t>(2 * a)] + 1;
    g.spacing[a] = file.spacing[a];
    // Point ijk sits at Origin + Direction (ijk * Spacing), ijk counted from extent 0.
    const double sign = file.direction[static_cast<std::size_t>(4 * a)] < 0 ? -1.0 : 1.0;
    g.origin[a] = file.origin[a] +
                  sign * static_cast<double>(file.wholeExtent[static_cast<std::size_t>(2 * a)]) * file.spacing[a];
  }
  return g;
}

}  // namespace

namespace vti {

Volume loadFile(const std::string& path, const LoadOptions& options) {
  const VtiFile file = XmlScanner(path).scan();
  const auto flips = flippedAxes(path, file);
  if (file.pieceExtent != file.wholeExtent)
    fail(path, "the Piece's Extent differs from the WholeExtent; vl3 reads single-piece ImageData whole");
  const XmlArray& array = chooseArray(path, file, options.array);
  const std::string what = path + ": DataArray \"" + array.info.name + "\"";
  Geometry geometry = pointGeometry(file);
  if (array.info.association == "cell") geometry = cellCentredGeometry(geometry);
  const auto choice = parseComponentChoice(options.component, array.info.components, what);
  const Endian endian = file.byteOrder == "BigEndian" ? Endian::Big : Endian::Little;
  // Enough bytes must be there for what the extent promises, before the volume is allocated.
  const std::int64_t values = checkedVoxelCount(geometry.dims, what) * array.info.components;
  const std::int64_t available = (array.appended ? fileSize(path) : array.end) - array.offset;
  if (file.compressed && array.format != Format::Ascii)
    checkCompressedCanHold(available, values * static_cast<std::int64_t>(elementSize(array.element)), what);
  else if (array.format == Format::Ascii ? values > available / 2 + 1
                                         : values * static_cast<std::int64_t>(elementSize(array.element)) >
                                               (array.format == Format::Raw ? available : available / 4 * 3 + 3))
    fail(what, "the extent needs " + std::to_string(values) + " values, more than the " + std::to_string(available) +
                   " bytes of data there can hold (truncated file or wrong WholeExtent)");
  ArrayDecoder decoder(geometry, array.element, endian, array.info.components, choice, what);
  ArrayLocation where;
  where.format = array.format;
  where.start = array.offset;
  where.end = array.appended ? -1 : array.end;
  where.compressed = file.compressed && array.format != Format::Ascii;
  where.header64 = file.header64;
  where.endian = endian;
  FileReader in(path);
  vti::readArray(in, where, decoder, what);
  Volume volume = decoder.finish();
  for (int a = 0; a < 3; ++a)
    if (flips[static_cast<std::size_t>(a)]) reverseAxis(volume, a);
  if (options.spacing) volume.geometry().spacing = *options.spacing;
  if (options.origin) volume.geometry().origin = *options.origin;
  return volume;
}

FileDescription describeFile(const std::string& path, const LoadOptions& options) {
  const VtiFile file = XmlScanner(path).scan();
  FileDescription description;
  for (const auto& array : file.arrays) description.arrays.push_back(array.info);
  const XmlArray& array = chooseArray(path, file, options.array);
  chooseArray(description, array.info, options.component, path);
  std::string layout = array.appended ? "appended " + file.appendedEncoding
                                      : (array.format == Format::Ascii ? "inline ascii" : "inline base64");
  if (file.compressed && array.format != Format::Ascii)
    layout += ", zlib blocks with " + std::string(file.header64 ? "UInt64" : "UInt32") + " headers";
  description.notes.push_back(layout + ", " + file.byteOrder);
  const auto flips = flippedAxes(path, file);
  for (int a = 0; a < 3; ++a)
    if (flips[static_cast<std::size_t>(a)])
      description.notes.push_back("Direction flips axis " + std::to_string(a) + ": voxels reordered");
  return description;
}

}  // namespace vti

namespace {

class VtiLoader final : public Loader {
 public:
  std::string name() const override { return "vti"; }
  std::vector<std::string> extensions() const override { return {".vti"}; }
  bool sniff(std::span<const std::byte> head) const override {
    const std::string text(reinterpret_cast<const char*>(head.data()), head.size());
    return (text.rfind("<?xml", 0) == 0 || text.rfind("<VTKFile", 0) == 0) &&
           text.find("<VTKFile") != std::string::npos && text.find("ImageData") != std::string::npos;
  }

  Volume load(const std::string& path, const LoadOptions& options) const override {
    return vti::loadFile(path, options);
  }
  FileDescription describe(const std::string& path, const LoadOptions& options) const override {
    return vti::describeFile(path, options);
  }
};

}  // namespace

void registerVtiLoader(LoaderRegistry& registry) {
  registry.addType<VtiLoader>("vti", 0,
                              "VTK XML ImageData (.vti): inline/appended, ascii/base64/raw, zlib, point/cell data");
}

}  // namespace vl3
