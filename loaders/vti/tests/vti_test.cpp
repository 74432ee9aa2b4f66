// VTK XML ImageData: the real .vti files against their README facts, and fixtures written
// here in every layout (inline/appended, ascii/base64/raw, zlib with UInt32/UInt64 headers).
#include <gtest/gtest.h>

#include <sstream>

#include "loader_fixtures.hpp"

namespace vl3 {
namespace {

using test::load;

TEST(Vti, HydrogenZlibInlineWithDirection) {
  const Volume v = load(test::sharedData("vtk/hydrogen.vti"));
  EXPECT_EQ(v.dims(), Index3(64, 64, 64));
  EXPECT_EQ(v.type(), VoxelType::Float32);
  const ValueRange r = computeRange(v);
  EXPECT_GE(r.min, 0.0);
  EXPECT_LE(r.max, 1.0);
  EXPECT_GT(r.max, 0.99);
}

TEST(Vti, VaseAndItsFourComponentCopy) {
  const Volume vase = load(test::sharedData("vtk/vase.vti"));
  EXPECT_EQ(vase.dims(), Index3(115, 101, 75));
  EXPECT_EQ(vase.type(), VoxelType::UInt8);
  EXPECT_EQ(computeRange(vase).max, 239);
  // Second path: every component of the 4-component copy holds the same grey values.
  for (const char* component : {"0", "1", "2", "3"}) {
    LoadOptions options;
    options.component = component;
    const Volume one = load(test::sharedData("vtk/vase_4comp.vti"), options);
    EXPECT_EQ(one.type(), VoxelType::UInt8);
    test::expectSameVolume(vase, one);
  }
  test::expectSameRender(vase, load(test::sharedData("vtk/vase_4comp.vti"), [] {
                           LoadOptions options;
                           options.component = "0";
                           return options;
                         }()));
  const Volume magnitude = load(test::sharedData("vtk/vase_4comp.vti"));
  EXPECT_EQ(magnitude.type(), VoxelType::Float32);
  EXPECT_DOUBLE_EQ(computeRange(magnitude).max, 2 * 239.0);
}

TEST(Vti, AmrPieceAppendedRawCellData) {
  const std::string path =
      test::sharedData("amr/vtk_overlapping_amr/HierarchicalBoxDataset.v1.1/HierarchicalBoxDataset.v1.1_0.vti");
  LoadOptions depth;
  depth.array = "Depth";
  const Volume v = load(path, depth);
  EXPECT_EQ(v.dims(), Index3(4, 3, 3));  // extent 0 4 0 3 0 3 in points: 4 x 3 x 3 cells
  EXPECT_EQ(v.type(), VoxelType::Int32);
  EXPECT_NEAR(v.geometry().spacing.x, 0.833333, 1e-5);
  EXPECT_NEAR(v.geometry().spacing.z, 0.666667, 1e-5);
  // Cell centres: half a cell in from the origin (-1.75, -1.25, 0).
  EXPECT_NEAR(v.geometry().origin.x, -1.75 + 0.5 * 0.833333, 1e-5);
  EXPECT_NEAR(v.geometry().origin.z, 0.5 * 0.666667, 1e-5);
  EXPECT_EQ(computeRange(v).max, 0);  // level 0
  // VectorXYZ holds each cell centre's coordinates: a check of geometry and values together,
  // read from a second appended offset.
  for (int axis = 0; axis < 3; ++axis) {
    LoadOptions xyz;
    xyz.array = "VectorXYZ";
    xyz.component = std::to_string(axis);
    const Volume c = load(path, xyz);
    EXPECT_EQ(c.type(), VoxelType::Float64);
    for (std::int64_t z = 0; z < 3; ++z)
      for (std::int64_t y = 0; y < 3; ++y)
        for (std::int64_t x = 0; x < 4; ++x)
          ASSERT_NEAR(
              c.value(x, y, z),
              c.geometry().origin[axis] + static_cast<double>(Index3(x, y, z)[axis]) * c.geometry().spacing[axis],
              1e-9);
  }
}

struct Layout {
  std::string name;
  std::string format;  // ascii, binary, appended-raw, appended-base64
  bool compressed;
  bool header64;
  bool bigEndian;
};

// One float32 array (plus an int16 decoy before it) over extent 2..6, 1..4, 0..2.
std::string writeVti(const Layout& layout, const std::vector<double>& values, const std::string& path) {
  const std::string byteOrder = layout.bigEndian ? "BigEndian" : "LittleEndian";
  const std::string headerType = layout.header64 ? "UInt64" : "UInt32";
  auto word = [&](std::uint64_t v) {
    return layout.header64 ? test::packed<std::uint64_t>({static_cast<double>(v)}, layout.bigEndian)
                           : test::packed<std::uint32_t>({static_cast<double>(v)}, layout.bigEndian);
  };
  auto blockOf = [&](const std::string& data, bool encode) {
    std::string header, body;
    if (layout.compressed) {
      const std::size_t blockSize = 64;
      std::vector<std::string> blocks;
      for (std::size_t i = 0; i < data.size(); i += blockSize)
        blocks.push_back(test::zlibCompress(data.substr(i, blockSize)));
      header = word(blocks.size()) + word(blockSize) + word(data.size() % blockSize);
      for (const auto& b : blocks) header += word(b.size()), body += b;
    } else {
      header = word(data.size());
      body = data;
    }
    if (!encode) return header + body;
    // Compressed: header and blocks encoded apart, as VTK writes them; plain: one stream.
    return layout.compressed ? test::base64(header) + test::base64(body) : test::base64(header + body);
  };
  const std::string decoy = test::packed<std::int16_t>(std::vector<double>(values.size(), 7.0), layout.bigEndian);
  const std::string data = test::packed<float>(values, layout.bigEndian);
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"" << byteOrder
      << "\" header_type=\"" << headerType << "\"" << (layout.compressed ? " compressor=\"vtkZLibDataCompressor\"" : "")
      << ">\n  <ImageData WholeExtent=\"2 6 1 4 0 2\" Origin=\"10 20 30\" Spacing=\"0.5 0.25 2\">\n"
      << "    <Piece Extent=\"2 6 1 4 0 2\">\n      <PointData Scalars=\"field\">\n";
  std::string appended;
  auto array = [&](const std::string& name, const std::string& type, const std::string& bytes,
                   const std::vector<double>& asText) {
    xml << "        <DataArray type=\"" << type << "\" Name=\"" << name << "\" format=\"";
    if (layout.format == "ascii") {
      xml << "ascii\">\n";
      for (double v : asText) xml << v << " ";
      xml << "\n        </DataArray>\n";
    } else if (layout.format == "binary") {
      xml << "binary\">\n          " << blockOf(bytes, true) << "\n        </DataArray>\n";
    } else {
      xml << "appended\" offset=\"" << appended.size() << "\"/>\n";
      appended += blockOf(bytes, layout.format == "appended-base64");
    }
  };
  array("decoy", "Int16", decoy, std::vector<double>(values.size(), 7.0));
  array("field", "Float32", data, values);
  xml << "      </PointData>\n    </Piece>\n  </ImageData>\n";
  if (!appended.empty())
    xml << "  <AppendedData encoding=\"" << (layout.format == "appended-raw" ? "raw" : "base64") << "\">\n   _"
        << appended << "\n  </AppendedData>\n";
  xml << "</VTKFile>\n";
  test::writeFile(path, xml.str());
  return path;
}

class VtiLayouts : public ::testing::TestWithParam<Layout> {};

TEST_P(VtiLayouts, EveryLayoutReadsTheSameValues) {
  const Index3 dims(5, 4, 3);
  auto values = test::fixtureValues(dims);
  for (auto& v : values) v = v / 7.0 - 3.0;  // not integers, so float32 is exercised
  const std::string path = writeVti(GetParam(), values, test::temporaryPath("layout_" + GetParam().name + ".vti"));
  const Volume v = load(path);
  ASSERT_EQ(v.dims(), dims);
  EXPECT_EQ(v.type(), VoxelType::Float32);
  // WholeExtent starts at (2, 1, 0): the origin moves by that many spacings.
  EXPECT_EQ(v.geometry().origin, glm::dvec3(11, 20.25, 30));
  EXPECT_EQ(v.geometry().spacing, glm::dvec3(0.5, 0.25, 2));
  const auto got = test::allValues(v);
  for (std::size_t i = 0; i < values.size(); ++i)
    ASSERT_NEAR(got[i], values[i], GetParam().format == "ascii" ? 1e-4 : 1e-6 * std::abs(values[i]) + 1e-6) << i;
  LoadOptions decoy;
  decoy.array = "decoy";
  EXPECT_EQ(computeRange(load(path, decoy)).max, 7.0);
}

INSTANTIATE_TEST_SUITE_P(AllLayouts, VtiLayouts,
                         ::testing::Values(Layout{"ascii", "ascii", false, false, false},
                                           Layout{"base64", "binary", false, false, false},
                                           Layout{"base64_zlib32", "binary", true, false, false},
                                           Layout{"base64_zlib64", "binary", true, true, false},
                                           Layout{"base64_big_endian", "binary", false, false, true},
                                           Layout{"appended_raw", "appended-raw", false, false, false},
                                           Layout{"appended_raw_zlib64_big", "appended-raw", true, true, true},
                                           Layout{"appended_base64_zlib", "appended-base64", true, false, false},
                                           Layout{"appended_base64", "appended-base64", false, true, false}),
                         [](const auto& layout) { return layout.param.name; });

TEST(Vti, DirectionFlipsAreReorderedAndRotationsRefused) {
  const Index3 dims(5, 4, 3);
  const auto values = test::fixtureValues(dims);
  const std::string plain =
      writeVti({"plain", "binary", false, false, false}, values, test::temporaryPath("dir_plain.vti"));
  std::string text = test::readWhole(plain);
  const std::string spacing = "Spacing=\"0.5 0.25 2\"";
  const std::size_t cut = text.find(spacing) + spacing.size();
  test::writeFile(test::temporaryPath("dir_flipped.vti"),
                  text.substr(0, cut) + " Direction=\"-1 0 0 0 1 0 0 0 1\"" + text.substr(cut));
  const Volume a = load(plain), b = load(test::temporaryPath("dir_flipped.vti"));
  for (std::int64_t z = 0; z < 3; ++z)
    for (std::int64_t y = 0; y < 4; ++y)
      for (std::int64_t x = 0; x < 5; ++x) ASSERT_EQ(b.value(x, y, z), a.value(4 - x, y, z));
  // Point i of the flipped file is at 10 - (2 + i) * 0.5; the reordered grid starts at i = 6.
  EXPECT_DOUBLE_EQ(b.geometry().origin.x, 10 - 6 * 0.5);
  test::writeFile(test::temporaryPath("dir_rotated.vti"),
                  text.substr(0, cut) + " Direction=\"0 1 0 1 0 0 0 0 1\"" + text.substr(cut));
  test::expectErrorMentioning([&] { load(test::temporaryPath("dir_rotated.vti")); },
                              {"dir_rotated.vti", "Direction", "not axis-aligned", "does not resample"});
}

// Corrupt zlib and base64, extents that disagree, unknown types and compressors, other
// datasets, bad XML, offsets past the end: each refused naming the file and the fault.
TEST(Vti, MalformedFilesAreRefusedByName) {
  const std::string vase = test::sharedData("vtk/vase.vti");
  const std::string text = test::readWhole(vase);
  // A byte in the middle of the zlib stream, changed to another base64 letter.
  const auto data = text.find("format=\"binary\"");
  const auto middle = text.find('>', data) + 2000;
  std::string corrupt = text;
  corrupt[middle] = corrupt[middle] == 'A' ? 'B' : 'A';
  test::writeFile(test::temporaryPath("corrupt_zlib.vti"), corrupt);
  test::expectLoadErrorMentions(test::temporaryPath("corrupt_zlib.vti"), {"SLCImage", "corrupt"});
  std::string badBase64 = text;
  badBase64[middle] = '!';
  test::writeFile(test::temporaryPath("bad_base64.vti"), badBase64);
  test::expectLoadErrorMentions(test::temporaryPath("bad_base64.vti"), {"bad base64 character '!'"});
  test::expectLoadErrorMentions(test::edited(vase, "more_extent.vti", "xtent=\"0 114", "xtent=\"0 115"),
                                {"SLCImage", "the extent and type need"});
  test::expectLoadErrorMentions(test::edited(vase, "negative_extent.vti", "xtent=\"0 114", "xtent=\"0 -114"),
                                {"WholeExtent", "ends before it starts"});
  test::expectLoadErrorMentions(test::edited(vase, "absurd_extent.vti", "xtent=\"0 114", "xtent=\"0 999999999"),
                                {"more than zlib can expand"});
  test::expectLoadErrorMentions(test::edited(vase, "int128.vti", "type=\"UInt8\"", "type=\"Int128\""),
                                {"type 'Int128'"});
  test::expectLoadErrorMentions(test::edited(vase, "lz4.vti", "vtkZLibDataCompressor", "vtkLZ4DataCompressor"),
                                {"vtkLZ4DataCompressor"});
  test::expectLoadErrorMentions(
      test::edited(vase, "unstructured.vti", "type=\"ImageData\"", "type=\"UnstructuredGrid\""),
      {"UnstructuredGrid", "ImageData only"});
  test::expectLoadErrorMentions(test::edited(vase, "not_xml.vti", "<ImageData", "<ImageData <"), {"XML error"});
  const std::string piece =
      test::sharedData("amr/vtk_overlapping_amr/HierarchicalBoxDataset.v1.1/HierarchicalBoxDataset.v1.1_0.vti");
  const std::string pieceText = test::readWhole(piece);
  const auto offset = pieceText.find("offset=\"", pieceText.find("Name=\"VectorXYZ\""));
  std::string past = pieceText;
  past.replace(offset, std::string("offset=\"0\"").size(), "offset=\"99999999\"");
  test::writeFile(test::temporaryPath("offset_past_end.vti"), past);
  test::expectLoadErrorMentions(test::temporaryPath("offset_past_end.vti"), {"VectorXYZ", "past the end"});
}

}  // namespace
}  // namespace vl3
