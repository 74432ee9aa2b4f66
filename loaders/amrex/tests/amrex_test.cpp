// The AMReX loader against the real plotfile of ../shared/data/amr (levels, boxes, fields and
// placement as its README lists them, values the files hold), regions, and broken copies.
#include <gtest/gtest.h>

#include <filesystem>

#include "loader_fixtures.hpp"
#include "vl3/io.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {
namespace {

const std::string kPlotfile = "amr/amrex_plt1_Y";

namespace fs = std::filesystem;
using test::copyOf;
using test::notesMention;
using test::replaceInFile;

using test::describeFile;
using test::expectTruncationsRefused;
using test::loadArray;

TEST(AmrexPlotfile, LevelsBoxesAndFieldsAsTheReadmeLists) {
  const std::string path = test::sharedData(kPlotfile);
  const Volume v = loadArray(path);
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
  const FileDescription d = describeFile(path);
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
  const ValueRange water = computeRange(loadArray(path, "Y(H2O)"));
  EXPECT_EQ(water.min, static_cast<double>(static_cast<float>(5.6778470341907143e-11)));
  EXPECT_EQ(water.max, static_cast<double>(static_cast<float>(0.08165388135997632)));
  const ValueRange hydrogen = computeRange(loadArray(path, "Y(H)"));
  EXPECT_EQ(hydrogen.min, static_cast<double>(static_cast<float>(-2.098366129631689e-23)));
  EXPECT_EQ(hydrogen.max, static_cast<double>(static_cast<float>(1.931134614444334e-05)));
  // The Header names the folder's format too.
  EXPECT_EQ(computeRange(loadArray(joinPath(path, "Header"), "Y(H2O)")).max, water.max);
  test::expectErrorMentioning([&] { loadArray(path, "Y(CO2)"); }, {"no field named 'Y(CO2)'", "Y(H2O)", "Y(O2)"});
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
  test::expectErrorMentioning([&] { loadArray(copy); }, {"Cell_D_00001", "truncated"});
  copy = copyOf(kPlotfile, "plt_version");
  replaceInFile(copy + "/Header", "HyperCLaw-V1.1", "HyperCLaw-V9.9");
  test::expectErrorMentioning([&] { loadArray(copy, "Y(H)"); }, {"Header", "HyperCLaw-V1.1"});
  copy = copyOf(kPlotfile, "plt_no_cell_h");
  fs::remove(copy + "/Level_1/Cell_H");
  test::expectErrorMentioning([&] { loadArray(copy); }, {"Level_1/Cell_H", "missing"});
  copy = copyOf(kPlotfile, "plt_offset");
  replaceInFile(copy + "/Level_1/Cell_H", "FabOnDisk: Cell_D_00001 16470", "FabOnDisk: Cell_D_00001 99999999");
  test::expectErrorMentioning([&] { loadArray(copy); }, {"Cell_D_00001", "past its end"});
  copy = copyOf(kPlotfile, "plt_boxes");
  replaceInFile(copy + "/Level_1/Cell_H", "(8 0", "(7 0");
  test::expectErrorMentioning([&] { loadArray(copy); }, {"Cell_H", "7 boxes", "8"});
}

TEST(AmrexPlotfile, CutHeadersAreRefused) {
  const std::string copy = copyOf(kPlotfile, "plt_cut");
  expectTruncationsRefused(copy + "/Header", copy + "/Header", "");
  expectTruncationsRefused(copy + "/Level_2/Cell_H", copy + "/Header", "");
}

}  // namespace
}  // namespace vl3
