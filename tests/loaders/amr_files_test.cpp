// The AMR loaders against the real hierarchies of ../shared/data/amr (levels, boxes, fields and
// placement as its README lists them, values the files hold), regions, and broken copies.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "loader_fixtures.hpp"
#include "vl3/io.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {
namespace {

namespace fs = std::filesystem;

const std::string kPlotfile = "amr/amrex_plt1_Y";
const std::string kVthb = "amr/vtk_overlapping_amr/HierarchicalBoxDataset.v1.1.vthb";

Volume load(const std::string& path, const std::string& array = "") {
  LoadOptions options;
  options.array = array;
  return test::load(path, options);
}

FileDescription describe(const std::string& path) {
  return selectLoader(builtinRegistries(), path, {})->describe(path, {});
}

bool notesMention(const FileDescription& d, const std::string& words) {
  for (const auto& note : d.notes)
    if (note.find(words) != std::string::npos) return true;
  return false;
}

// A writable copy of a shared data folder, to break.
std::string copyOf(const std::string& relative, const std::string& name) {
  const std::string to = test::temporaryPath(name);
  fs::remove_all(to);
  fs::copy(test::sharedData(relative), to, fs::copy_options::recursive);
  for (const auto& entry : fs::recursive_directory_iterator(to))
    fs::permissions(entry.path(), fs::perms::owner_write, fs::perm_options::add);
  return to;
}

void replaceInFile(const std::string& path, const std::string& from, const std::string& to) {
  std::string text = test::readWhole(path);
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  test::writeFile(path, text);
}

TEST(AmrexPlotfile, LevelsBoxesAndFieldsAsTheReadmeLists) {
  const std::string path = test::sharedData(kPlotfile);
  const Volume v = load(path);
  ASSERT_NE(v.sparse(), nullptr);
  // Domains 8^3 / 16^3 / 32^3 on [0, 0.016]^3: the lattice is the finest cells' centres.
  EXPECT_EQ(v.dims(), Index3(32));
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(v.geometry().spacing[a], 0.0005, 1e-15);
    EXPECT_NEAR(v.geometry().origin[a], 0.00025, 1e-15);
  }
  const auto& levels = v.sparse()->levels();
  ASSERT_EQ(levels.size(), 3u);
  EXPECT_EQ(levels[0].dims, Index3(8));
  EXPECT_EQ(levels[1].dims, Index3(16));
  EXPECT_EQ(levels[2].dims, Index3(32));
  const FileDescription d = describe(path);
  ASSERT_EQ(d.arrays.size(), 4u);
  EXPECT_EQ(d.arrays[0].name, "Y(H)");
  EXPECT_EQ(d.arrays[3].name, "Y(O2)");
  EXPECT_EQ(d.arrays[2].type, "float64");
  EXPECT_EQ(d.chosen, "Y(H)");
  EXPECT_TRUE(notesMention(d, "level 0: 1 boxes"));
  EXPECT_TRUE(notesMention(d, "level 1: 8 boxes"));
  EXPECT_TRUE(notesMention(d, "level 2: 64 boxes"));
  EXPECT_TRUE(notesMention(d, "float64 little-endian"));
}

// A range spans every level's cells; here level 2's FABs hold the extremes (as Level_2/Cell_H
// lists them), read from 64 boxes in 4 files at their FabOnDisk offsets.
TEST(AmrexPlotfile, FieldsHoldTheFinestLevelsValues) {
  const std::string path = test::sharedData(kPlotfile);
  const ValueRange water = computeRange(load(path, "Y(H2O)"));
  EXPECT_EQ(water.min, static_cast<double>(static_cast<float>(5.6778470341907143e-11)));
  EXPECT_EQ(water.max, static_cast<double>(static_cast<float>(0.08165388135997632)));
  const ValueRange hydrogen = computeRange(load(path, "Y(H)"));
  EXPECT_EQ(hydrogen.min, static_cast<double>(static_cast<float>(-2.098366129631689e-23)));
  EXPECT_EQ(hydrogen.max, static_cast<double>(static_cast<float>(1.931134614444334e-05)));
  // The Header names the folder's format too.
  EXPECT_EQ(computeRange(load(joinPath(path, "Header"), "Y(H2O)")).max, water.max);
  test::expectErrorMentioning([&] { load(path, "Y(CO2)"); }, {"no field named 'Y(CO2)'", "Y(H2O)", "Y(O2)"});
}

TEST(AmrexPlotfile, ARegionReadsOnlyTheBoxesItReaches) {
  const std::string path = test::sharedData(kPlotfile);
  const auto loader = selectLoader(builtinRegistries(), path, {});
  const Volume whole = loader->load(path, {});
  const std::int64_t before = bytesReadFromFiles();
  const Volume part = loader->loadRegion(path, {}, Index3(0), Index3(9, 31, 31));
  const std::int64_t regionBytes = bytesReadFromFiles() - before;
  const std::int64_t start = bytesReadFromFiles();
  loader->load(path, {});
  EXPECT_LT(regionBytes, (bytesReadFromFiles() - start) * 3 / 4);
  EXPECT_LT(part.sparse()->brickCount(), whole.sparse()->brickCount());
  for (const glm::dvec3 p : {glm::dvec3(0.0), glm::dvec3(9.0, 17.3, 30.5), glm::dvec3(4.5, 4.5, 4.5)})
    EXPECT_EQ(part.sparse()->sample(p), whole.sparse()->sample(p));
}

TEST(AmrexPlotfile, BrokenCopiesAreRefusedByName) {
  std::string copy = copyOf(kPlotfile, "plt_truncated");
  fs::resize_file(copy + "/Level_2/Cell_D_00001", 100000);
  test::expectErrorMentioning([&] { load(copy); }, {"Cell_D_00001", "truncated"});
  copy = copyOf(kPlotfile, "plt_version");
  replaceInFile(copy + "/Header", "HyperCLaw-V1.1", "HyperCLaw-V9.9");
  test::expectErrorMentioning([&] { load(copy, "Y(H)"); }, {"Header", "HyperCLaw-V1.1"});
  copy = copyOf(kPlotfile, "plt_no_cell_h");
  fs::remove(copy + "/Level_1/Cell_H");
  test::expectErrorMentioning([&] { load(copy); }, {"Level_1/Cell_H", "missing"});
  copy = copyOf(kPlotfile, "plt_offset");
  replaceInFile(copy + "/Level_1/Cell_H", "FabOnDisk: Cell_D_00001 16470", "FabOnDisk: Cell_D_00001 99999999");
  test::expectErrorMentioning([&] { load(copy); }, {"Cell_D_00001", "past its end"});
  copy = copyOf(kPlotfile, "plt_boxes");
  replaceInFile(copy + "/Level_1/Cell_H", "(8 0", "(7 0");
  test::expectErrorMentioning([&] { load(copy); }, {"Cell_H", "7 boxes", "8"});
}

// The Enzo sample of ../shared/data/amr is HDF5, which vl3 does not read: each way in is named.
TEST(AmrFormats, EnzoAndHdf5AreRefusedByName) {
  const std::string folder = test::sharedData("amr/enzo_moving7/DD0010");
  test::expectErrorMentioning([&] { load(folder); }, {"Enzo output folder", "moving7_0010.hierarchy", ".vthb"});
  test::expectErrorMentioning([&] { load(folder + "/moving7_0010.hierarchy"); }, {"Enzo output folder"});
  test::expectErrorMentioning([&] { load(folder + "/moving7_0010.cpu0000"); }, {"HDF5 file", "AMReX plotfiles"});
}

bool vthbBuilt() { return builtinRegistries().loaders.find("vthb") != nullptr; }

// A header or index file cut anywhere: an error naming the copy, never a crash or a volume.
void expectTruncationsRefused(const std::string& file, const std::string& input, const std::string& array) {
  const std::string whole = test::readWhole(file);
  for (double fraction : {0.0, 0.01, 0.25, 0.5, 0.75, 0.97}) {
    test::writeFile(file, whole.substr(0, static_cast<std::size_t>(fraction * whole.size())));
    test::expectErrorMentioning([&] { load(input, array); }, {fs::path(input).parent_path().filename().string()});
  }
  test::writeFile(file, whole);
  EXPECT_NO_THROW(load(input, array));
}

TEST(AmrexPlotfile, CutHeadersAreRefused) {
  const std::string copy = copyOf(kPlotfile, "plt_cut");
  expectTruncationsRefused(copy + "/Header", copy + "/Header", "");
  expectTruncationsRefused(copy + "/Level_2/Cell_H", copy + "/Header", "");
}

TEST(OverlappingAmr, LevelsAndBlocksAsTheReadmeLists) {
  if (!vthbBuilt()) GTEST_SKIP() << "built without the vti loader (expat), which vthb reads pieces with";
  const std::string path = test::sharedData(kVthb);
  const Volume v = load(path, "TestX");
  ASSERT_NE(v.sparse(), nullptr);
  ASSERT_EQ(v.sparse()->levels().size(), 4u);
  // Level 0 is 4x3x3 cells of 0.833 x 0.833 x 0.667 from (-1.75, -1.25, 0); three halvings.
  EXPECT_EQ(v.dims(), Index3(32, 24, 24));
  EXPECT_NEAR(v.geometry().spacing.x, 0.833333 / 8, 1e-7);
  EXPECT_NEAR(v.geometry().spacing.z, 0.666667 / 8, 1e-7);
  EXPECT_NEAR(v.geometry().origin.x, -1.75 + 0.5 * 0.833333 / 8, 1e-6);
  EXPECT_NEAR(v.geometry().origin.y, -1.25 + 0.5 * 0.833333 / 8, 1e-6);
  const FileDescription d = describe(path);
  for (const char* level : {"level 0: 1 boxes", "level 1: 8 boxes", "level 2: 40 boxes", "level 3: 32 boxes"})
    EXPECT_TRUE(notesMention(d, level)) << level;
  EXPECT_TRUE(notesMention(d, "81 .vti pieces"));
  ASSERT_EQ(d.arrays.size(), 5u);
  EXPECT_EQ(d.arrays[1].name, "TestX");
  EXPECT_EQ(d.arrays[1].association, "cell");
}

// The pieces' own "Depth" (their level) and "BlockId" arrays show which level each point took.
TEST(OverlappingAmr, EachPointTakesTheFinestLevelCoveringIt) {
  if (!vthbBuilt()) GTEST_SKIP() << "built without the vti loader (expat), which vthb reads pieces with";
  const std::string path = test::sharedData(kVthb);
  const Volume depth = load(path, "Depth");
  // The range spans every level's cells; on the lattice, level 1 covers the whole domain, so
  // no point falls back to level 0.
  EXPECT_EQ(computeRange(depth).min, 0.0);
  EXPECT_EQ(computeRange(depth).max, 3.0);
  const ValueRange lattice = computeRange(densify(depth));
  EXPECT_EQ(lattice.min, 1.0);
  EXPECT_EQ(lattice.max, 3.0);
  // Block 50 is level 3's amr_box (3..5, 18..20, 6..8).
  EXPECT_EQ(depth.value(4, 19, 7), 3.0);
  EXPECT_EQ(load(path, "BlockId").value(4, 19, 7), 50.0);
  // TestX stays within the pieces' own ranges (RangeMin of block 50 is the lowest).
  const ValueRange testX = computeRange(load(path, "TestX"));
  EXPECT_GE(testX.min, -2.8958333358 - 1e-6);
  EXPECT_LE(testX.max, 2.0 + 1e-6);
}

// The real hierarchies through every backend the build has, against the double reference.
TEST(OverlappingAmr, RealHierarchiesRenderAlikeOnEveryBackend) {
  if (!vthbBuilt()) GTEST_SKIP() << "built without the vti loader (expat), which vthb reads pieces with";
  for (const auto& [path, array] : {std::pair{kVthb, "TestX"}, std::pair{kPlotfile, "Y(H2)"}}) {
    const Volume amr = load(test::sharedData(path), array);
    const ValueRange range = computeRange(amr);
    const TransferFunction tf = TransferFunction::ramp(range.min, range.max, 0.5);
    const Camera camera = test::standardCameras(amr.geometry()).front().camera;
    const Image reference = test::renderVolume("reference", amr, camera, tf, 48, 40, 0.8, 1, 1.0);
    ASSERT_GT(test::coveredPixels(reference), 100) << path;
    for (const std::string& backend : test::availableBackends()) {
      const Image image = test::renderVolume(backend, amr, camera, tf, 48, 40, 0.8, 1, 1.0);
      EXPECT_EQ(test::budgetViolation(test::compareImages(reference, image), {}), "") << backend << ", " << path;
    }
  }
}

TEST(OverlappingAmr, BrokenCopiesAreRefusedByName) {
  if (!vthbBuilt()) GTEST_SKIP() << "built without the vti loader (expat), which vthb reads pieces with";
  const std::string folder = copyOf("amr/vtk_overlapping_amr", "vthb_broken");
  const std::string index = folder + "/HierarchicalBoxDataset.v1.1.vthb";
  expectTruncationsRefused(index, index, "TestX");
  replaceInFile(index, "amr_box=\"3 5 18 20 6 8\"", "amr_box=\"3 6 18 20 6 8\"");
  test::expectErrorMentioning([&] { load(index, "TestX"); }, {"_50.vti", "amr_box has 4x3x3"});
  replaceInFile(index, "amr_box=\"3 6 18 20 6 8\"", "amr_box=\"4 6 18 20 6 8\"");
  test::expectErrorMentioning([&] { load(index, "TestX"); }, {"_50.vti", "not where its amr_box puts it"});
  replaceInFile(index, "amr_box=\"4 6 18 20 6 8\"", "amr_box=\"3 5 18 20 6 8\"");
  fs::remove(folder + "/HierarchicalBoxDataset.v1.1/HierarchicalBoxDataset.v1.1_61.vti");
  test::expectErrorMentioning([&] { load(index, "TestX"); }, {"_61.vti"});
  replaceInFile(index, "version=\"1.1\"", "version=\"1.0\"");
  test::expectErrorMentioning([&] { load(index, "TestX"); }, {"version \"1.0\"", "1.1"});
}

}  // namespace
}  // namespace vl3
