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
  std::string loader;  // seeds of loaders this build left out are not tried
  std::string name;
  std::string source;  // a real or fixture file; detached data files are copied beside it
  std::vector<std::string> companions;
};

std::vector<Seed> seeds() {
  std::vector<Seed> all = {
      {"nrrd", "nrrd_attached_gzip", test::testData("ramp_float_gzip.nrrd"), {}},
      {"nrrd", "nrrd_detached", test::testData("ramp_int16_be.nhdr"), {test::testData("ramp_int16_be.raw")}},
      {"metaimage", "metaimage_local", test::testData("ramp_uint16.mha"), {}},
      {"vtk", "vtk_binary", test::sharedData("vtk/ironProt.vtk"), {}},
      {"vtk", "vtk_ascii", test::sharedData("vtk/matrix.vtk"), {}},
      {"vti", "vti_inline_zlib", test::sharedData("vtk/vase.vti"), {}},
      {"vti",
       "vti_appended_raw",
       test::sharedData("amr/vtk_overlapping_amr/HierarchicalBoxDataset.v1.1/HierarchicalBoxDataset.v1.1_0.vti"),
       {}},
      {"dicom", "dicom_slice", test::sharedData("dicom/pydicom/CT_small.dcm"), {}}};
  std::erase_if(all, [](const Seed& seed) { return !test::loaderCompiled(seed.loader); });
  return all;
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

TEST(Malformed, LegacyVtk) {
  const std::string iron = test::sharedData("vtk/ironProt.vtk");
  test::expectLoadErrorMentions(test::edited(iron, "bad_dims.vtk", "DIMENSIONS 68 68 68", "DIMENSIONS 68 -5 68"),
                                {"DIMENSIONS", "-5"});
  test::expectLoadErrorMentions(
      test::edited(iron, "huge_dims.vtk", "DIMENSIONS 68 68 68", "DIMENSIONS 100000 100000 100000"),
      {"POINT_DATA", "disagrees"});
  test::expectLoadErrorMentions(test::edited(iron, "disagree.vtk", "POINT_DATA 314432", "POINT_DATA 314431"),
                                {"POINT_DATA", "disagrees"});
  test::expectLoadErrorMentions(test::edited(iron, "bit.vtk", "unsigned_char", "bit"), {"data type 'bit'"});
  test::expectLoadErrorMentions(test::edited(iron, "keyword.vtk", "ORIGIN", "ORIGINS"), {"unknown keyword 'ORIGINS'"});
  const std::string matrix = test::sharedData("vtk/matrix.vtk");
  test::expectLoadErrorMentions(
      test::edited(matrix, "word.vtk", "LOOKUP_TABLE default\n0 ", "LOOKUP_TABLE default\nzero.five "),
      {"'zero.five' is not a number"});
  test::expectLoadErrorMentions(
      test::edited(matrix, "fewer.vtk", "POINT_DATA 50", "POINT_DATA 50\nFIELD f 1\nx 1 99 float\n1 2"),
      {"file ends after"});
}

TEST(Malformed, NrrdAndMetaImage) {
  const std::string nhdr = test::testData("ramp_int16_be.nhdr");
  const std::string folder = fs::path(test::temporaryPath("x")).parent_path().string();
  fs::copy_file(test::testData("ramp_int16_be.raw"), folder + "/ramp_int16_be.raw",
                fs::copy_options::overwrite_existing);
  test::expectLoadErrorMentions(test::edited(nhdr, "disagree.nhdr", "sizes: 4 3 2", "sizes: 4 3 3"),
                                {"ramp_int16_be.raw", "too short"});
  test::expectLoadErrorMentions(
      test::edited(test::testData("ramp_float_gzip.nrrd"), "huge.nrrd", "sizes: ", "sizes: 1000"),
      {"more than zlib can expand"});
  std::string gz = test::readWhole(test::testData("ramp_float_gzip.nrrd"));
  gz[gz.size() - 30] = static_cast<char>(gz[gz.size() - 30] ^ 0x55);
  test::writeFile(test::temporaryPath("corrupt.nrrd"), gz);
  test::expectLoadErrorMentions(test::temporaryPath("corrupt.nrrd"), {"corrupt"});
  test::expectLoadErrorMentions(
      test::edited(test::testData("ramp_uint16.mha"), "type.mha", "MET_USHORT", "MET_QUATERNION"), {"MET_QUATERNION"});
}

TEST(Malformed, EmptyFilesAndFoldersNamedLikeFiles) {
  for (const std::string ext : {".vtk", ".vti", ".nrrd", ".nhdr", ".mhd", ".mha", ".dcm"}) {
    const std::string empty = test::temporaryPath("empty" + ext);
    test::writeFile(empty, "");
    test::expectLoadErrorMentions(empty, {});
    const std::string folder = test::temporaryPath("folder" + ext);
    fs::create_directories(folder);
    test::expectLoadErrorMentions(folder, {"folder"});
  }
  // A device where a file is expected never blocks or reads forever.
  LoadOptions vtk;
  vtk.loader = "vtk";
  EXPECT_NE(loadError("/dev/zero", vtk).find("not a regular file"), std::string::npos);
}

}  // namespace
}  // namespace vl3
