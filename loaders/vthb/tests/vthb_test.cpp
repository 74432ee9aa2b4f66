// The VTK overlapping-AMR loader against the real hierarchy of ../shared/data/amr (levels and
// blocks as its README lists them, the level each point takes, renders) and broken copies.
#include <gtest/gtest.h>

#include <filesystem>

#include "loader_fixtures.hpp"
#include "vl3/io.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {
namespace {

const std::string kPlotfile = "amr/amrex_plt1_Y";
const std::string kVthb = "amr/vtk_overlapping_amr/HierarchicalBoxDataset.v1.1.vthb";

namespace fs = std::filesystem;
using test::copyOf;
using test::notesMention;
using test::replaceInFile;

using test::describeFile;
using test::expectTruncationsRefused;
using test::loadArray;

TEST(OverlappingAmr, LevelsAndBlocksAsTheReadmeLists) {
  const std::string path = test::sharedData(kVthb);
  const Volume v = loadArray(path, "TestX");
  ASSERT_NE(v.sparse(), nullptr);
  ASSERT_EQ(v.sparse()->levels().size(), 4u);
  // Level 0 is 4x3x3 cells of 0.833 x 0.833 x 0.667 from (-1.75, -1.25, 0); three halvings.
  EXPECT_EQ(v.dims(), Index3(32, 24, 24));
  EXPECT_NEAR(v.geometry().spacing.x, 0.833333 / 8, 1e-7);
  EXPECT_NEAR(v.geometry().spacing.z, 0.666667 / 8, 1e-7);
  EXPECT_NEAR(v.geometry().origin.x, -1.75 + 0.5 * 0.833333 / 8, 1e-6);
  EXPECT_NEAR(v.geometry().origin.y, -1.25 + 0.5 * 0.833333 / 8, 1e-6);
  const FileDescription d = describeFile(path);
  for (const char* level : {"level 0: 1 boxes", "level 1: 8 boxes", "level 2: 40 boxes", "level 3: 32 boxes"})
    EXPECT_TRUE(notesMention(d, level)) << level;
  EXPECT_TRUE(notesMention(d, "81 .vti pieces"));
  ASSERT_EQ(d.arrays.size(), 5u);
  EXPECT_EQ(d.arrays[1].name, "TestX");
  EXPECT_EQ(d.arrays[1].association, "cell");
}

// The pieces' own "Depth" (their level) and "BlockId" arrays show which level each point took.
TEST(OverlappingAmr, EachPointTakesTheFinestLevelCoveringIt) {
  const std::string path = test::sharedData(kVthb);
  const Volume depth = loadArray(path, "Depth");
  // The range spans every level's cells; on the lattice, level 1 covers the whole domain, so
  // no point falls back to level 0.
  EXPECT_EQ(computeRange(depth).min, 0.0);
  EXPECT_EQ(computeRange(depth).max, 3.0);
  const ValueRange lattice = computeRange(densify(depth));
  EXPECT_EQ(lattice.min, 1.0);
  EXPECT_EQ(lattice.max, 3.0);
  // Block 50 is level 3's amr_box (3..5, 18..20, 6..8).
  EXPECT_EQ(depth.value(4, 19, 7), 3.0);
  EXPECT_EQ(loadArray(path, "BlockId").value(4, 19, 7), 50.0);
  // TestX stays within the pieces' own ranges (RangeMin of block 50 is the lowest).
  const ValueRange testX = computeRange(loadArray(path, "TestX"));
  EXPECT_GE(testX.min, -2.8958333358 - 1e-6);
  EXPECT_LE(testX.max, 2.0 + 1e-6);
}

// The real hierarchies through every backend the build has, against the double reference.
TEST(OverlappingAmr, RealHierarchiesRenderAlikeOnEveryBackend) {
  for (const auto& [path, array] : {std::pair{kVthb, "TestX"}, std::pair{kPlotfile, "Y(H2)"}}) {
    const Volume amr = loadArray(test::sharedData(path), array);
    const ValueRange range = computeRange(amr);
    const TransferFunction tf = TransferFunction::ramp(range.min, range.max, 0.5);
    const Camera camera = test::standardCameras(amr.geometry()).front().camera;
    const Image reference = test::renderVolume("reference", amr, camera, tf, 48, 40, 0.8, 1, 1.0);
    ASSERT_TRUE(test::showsSomething(reference, 100)) << path;
    for (const std::string& backend : test::availableBackends()) {
      const Image image = test::renderVolume(backend, amr, camera, tf, 48, 40, 0.8, 1, 1.0);
      EXPECT_EQ(test::budgetViolation(test::compareImages(reference, image), {}), "") << backend << ", " << path;
    }
  }
}

TEST(OverlappingAmr, BrokenCopiesAreRefusedByName) {
  const std::string folder = copyOf("amr/vtk_overlapping_amr", "vthb_broken");
  const std::string index = folder + "/HierarchicalBoxDataset.v1.1.vthb";
  expectTruncationsRefused(index, index, "TestX");
  replaceInFile(index, "amr_box=\"3 5 18 20 6 8\"", "amr_box=\"3 6 18 20 6 8\"");
  test::expectErrorMentioning([&] { loadArray(index, "TestX"); }, {"_50.vti", "amr_box has 4x3x3"});
  replaceInFile(index, "amr_box=\"3 6 18 20 6 8\"", "amr_box=\"4 6 18 20 6 8\"");
  test::expectErrorMentioning([&] { loadArray(index, "TestX"); }, {"_50.vti", "not where its amr_box puts it"});
  replaceInFile(index, "amr_box=\"4 6 18 20 6 8\"", "amr_box=\"3 5 18 20 6 8\"");
  fs::remove(folder + "/HierarchicalBoxDataset.v1.1/HierarchicalBoxDataset.v1.1_61.vti");
  test::expectErrorMentioning([&] { loadArray(index, "TestX"); }, {"_61.vti"});
  replaceInFile(index, "version=\"1.1\"", "version=\"1.0\"");
  test::expectErrorMentioning([&] { loadArray(index, "TestX"); }, {"version \"1.0\"", "1.1"});
}

}  // namespace
}  // namespace vl3
