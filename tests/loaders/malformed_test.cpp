// Malformed files, per parser: truncations at several offsets, sizes that disagree, bad
// base64, corrupt zlib, absurd dims, offsets past the end, unknown types, empty files and
// folders named like files. Each must raise vl3::Error naming the file and the fault; the
// suite also runs under the sanitizer build (scripts/fuzz.sh), where a crash would show.
#include <gtest/gtest.h>

#include <filesystem>

#include "loader_fixtures.hpp"
#include "vl3/io.hpp"

namespace vl3 {
namespace {

namespace fs = std::filesystem;
using test::loadError;

struct Seed {
  std::string name;
  std::string source;  // a real or fixture file; detached data files are copied beside it
  std::vector<std::string> companions;
};

std::vector<Seed> seeds() {
  return {{"nrrd_attached_gzip", test::testData("ramp_float_gzip.nrrd"), {}},
          {"nrrd_detached", test::testData("ramp_int16_be.nhdr"), {test::testData("ramp_int16_be.raw")}},
          {"metaimage_local", test::testData("ramp_uint16.mha"), {}},
          {"vtk_binary", test::sharedData("vtk/ironProt.vtk"), {}},
          {"vtk_ascii", test::sharedData("vtk/matrix.vtk"), {}},
          {"vti_inline_zlib", test::sharedData("vtk/vase.vti"), {}},
          {"vti_appended_raw",
           test::sharedData("amr/vtk_overlapping_amr/HierarchicalBoxDataset.v1.1/HierarchicalBoxDataset.v1.1_0.vti"),
           {}},
          {"dicom_slice", test::sharedData("dicom/pydicom/CT_small.dcm"), {}}};
}

// A copy of the seed truncated to `bytes`, in its own folder with its companions intact.
std::string truncatedCopy(const Seed& seed, std::int64_t bytes) {
  const std::string folder = test::temporaryPath("malformed_" + seed.name + "_" + std::to_string(bytes));
  fs::create_directories(folder);
  for (const auto& companion : seed.companions)
    fs::copy_file(companion, folder + "/" + fs::path(companion).filename().string(),
                  fs::copy_options::overwrite_existing);
  const std::string path = folder + "/" + fs::path(seed.source).filename().string();
  test::writeFile(path, test::readWhole(seed.source).substr(0, static_cast<std::size_t>(bytes)));
  return path;
}

TEST(Malformed, TruncatedAtSeveralOffsetsNameTheFile) {
  for (const auto& seed : seeds()) {
    ASSERT_EQ(loadError(seed.source), "") << seed.name << " must load whole";
    const std::int64_t size = fileSize(seed.source);
    for (std::int64_t bytes :
         {std::int64_t{0}, std::int64_t{1}, std::int64_t{16}, size / 4, size / 2, 3 * size / 4, size - 40}) {
      const std::string path = truncatedCopy(seed, bytes);
      const std::string message = loadError(path);
      EXPECT_NE(message, "") << seed.name << " truncated to " << bytes << " of " << size << " bytes loaded";
      EXPECT_NE(message.find(fs::path(seed.source).stem().string()), std::string::npos)
          << seed.name << " at " << bytes << ": " << message;
    }
  }
}

// The seed's text with every `from` replaced by `to` (which must be found).
std::string edited(const std::string& source, const std::string& name, const std::string& from, const std::string& to) {
  std::string text = test::readWhole(source);
  EXPECT_NE(text.find(from), std::string::npos) << "'" << from << "' in " << source;
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  const std::string path = test::temporaryPath(name);
  test::writeFile(path, text);
  return path;
}

void expectMentions(const std::string& path, const std::vector<std::string>& words, const LoadOptions& options = {}) {
  const std::string message = loadError(path, options);
  ASSERT_NE(message, "") << path << " loaded";
  EXPECT_NE(message.find(fs::path(path).filename().string()), std::string::npos) << message;
  for (const auto& word : words) EXPECT_NE(message.find(word), std::string::npos) << "'" << word << "' in " << message;
}

TEST(Malformed, LegacyVtk) {
  const std::string iron = test::sharedData("vtk/ironProt.vtk");
  expectMentions(edited(iron, "bad_dims.vtk", "DIMENSIONS 68 68 68", "DIMENSIONS 68 -5 68"), {"DIMENSIONS", "-5"});
  expectMentions(edited(iron, "huge_dims.vtk", "DIMENSIONS 68 68 68", "DIMENSIONS 100000 100000 100000"),
                 {"POINT_DATA", "disagrees"});
  expectMentions(edited(iron, "disagree.vtk", "POINT_DATA 314432", "POINT_DATA 314431"), {"POINT_DATA", "disagrees"});
  expectMentions(edited(iron, "bit.vtk", "unsigned_char", "bit"), {"data type 'bit'"});
  expectMentions(edited(iron, "keyword.vtk", "ORIGIN", "ORIGINS"), {"unknown keyword 'ORIGINS'"});
  const std::string matrix = test::sharedData("vtk/matrix.vtk");
  expectMentions(edited(matrix, "word.vtk", "LOOKUP_TABLE default\n0 ", "LOOKUP_TABLE default\nzero.five "),
                 {"'zero.five' is not a number"});
  expectMentions(edited(matrix, "fewer.vtk", "POINT_DATA 50", "POINT_DATA 50\nFIELD f 1\nx 1 99 float\n1 2"),
                 {"file ends after"});
}

TEST(Malformed, VtkXml) {
  const std::string vase = test::sharedData("vtk/vase.vti");
  const std::string text = test::readWhole(vase);
  // A byte in the middle of the zlib stream, changed to another base64 letter.
  const auto data = text.find("format=\"binary\"");
  const auto middle = text.find('>', data) + 2000;
  std::string corrupt = text;
  corrupt[middle] = corrupt[middle] == 'A' ? 'B' : 'A';
  test::writeFile(test::temporaryPath("corrupt_zlib.vti"), corrupt);
  expectMentions(test::temporaryPath("corrupt_zlib.vti"), {"SLCImage", "corrupt"});
  std::string badBase64 = text;
  badBase64[middle] = '!';
  test::writeFile(test::temporaryPath("bad_base64.vti"), badBase64);
  expectMentions(test::temporaryPath("bad_base64.vti"), {"bad base64 character '!'"});
  expectMentions(edited(vase, "more_extent.vti", "xtent=\"0 114", "xtent=\"0 115"),
                 {"SLCImage", "the extent and type need"});
  expectMentions(edited(vase, "negative_extent.vti", "xtent=\"0 114", "xtent=\"0 -114"),
                 {"WholeExtent", "ends before it starts"});
  expectMentions(edited(vase, "absurd_extent.vti", "xtent=\"0 114", "xtent=\"0 999999999"),
                 {"more than zlib can expand"});
  expectMentions(edited(vase, "int128.vti", "type=\"UInt8\"", "type=\"Int128\""), {"type 'Int128'"});
  expectMentions(edited(vase, "lz4.vti", "vtkZLibDataCompressor", "vtkLZ4DataCompressor"), {"vtkLZ4DataCompressor"});
  expectMentions(edited(vase, "unstructured.vti", "type=\"ImageData\"", "type=\"UnstructuredGrid\""),
                 {"UnstructuredGrid", "ImageData only"});
  expectMentions(edited(vase, "not_xml.vti", "<ImageData", "<ImageData <"), {"XML error"});
  const std::string piece =
      test::sharedData("amr/vtk_overlapping_amr/HierarchicalBoxDataset.v1.1/HierarchicalBoxDataset.v1.1_0.vti");
  const std::string pieceText = test::readWhole(piece);
  const auto offset = pieceText.find("offset=\"", pieceText.find("Name=\"VectorXYZ\""));
  std::string past = pieceText;
  past.replace(offset, std::string("offset=\"0\"").size(), "offset=\"99999999\"");
  test::writeFile(test::temporaryPath("offset_past_end.vti"), past);
  expectMentions(test::temporaryPath("offset_past_end.vti"), {"VectorXYZ", "past the end"});
}

TEST(Malformed, NrrdAndMetaImage) {
  const std::string nhdr = test::testData("ramp_int16_be.nhdr");
  const std::string folder = fs::path(test::temporaryPath("x")).parent_path().string();
  fs::copy_file(test::testData("ramp_int16_be.raw"), folder + "/ramp_int16_be.raw",
                fs::copy_options::overwrite_existing);
  expectMentions(edited(nhdr, "disagree.nhdr", "sizes: 4 3 2", "sizes: 4 3 3"), {"ramp_int16_be.raw", "too short"});
  expectMentions(edited(test::testData("ramp_float_gzip.nrrd"), "huge.nrrd", "sizes: ", "sizes: 1000"),
                 {"more than zlib can expand"});
  std::string gz = test::readWhole(test::testData("ramp_float_gzip.nrrd"));
  gz[gz.size() - 30] = static_cast<char>(gz[gz.size() - 30] ^ 0x55);
  test::writeFile(test::temporaryPath("corrupt.nrrd"), gz);
  expectMentions(test::temporaryPath("corrupt.nrrd"), {"corrupt"});
  expectMentions(edited(test::testData("ramp_uint16.mha"), "type.mha", "MET_USHORT", "MET_QUATERNION"),
                 {"MET_QUATERNION"});
}

TEST(Malformed, EmptyFilesAndFoldersNamedLikeFiles) {
  for (const std::string ext : {".vtk", ".vti", ".nrrd", ".nhdr", ".mhd", ".mha", ".dcm"}) {
    const std::string empty = test::temporaryPath("empty" + ext);
    test::writeFile(empty, "");
    expectMentions(empty, {});
    const std::string folder = test::temporaryPath("folder" + ext);
    fs::create_directories(folder);
    expectMentions(folder, {"folder"});
  }
  // A device where a file is expected never blocks or reads forever.
  LoadOptions vtk;
  vtk.loader = "vtk";
  EXPECT_NE(loadError("/dev/zero", vtk).find("not a regular file"), std::string::npos);
}

}  // namespace
}  // namespace vl3
