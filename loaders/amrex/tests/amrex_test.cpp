// The AMReX loader against the real plotfile of ../shared/data/amr (levels, boxes, fields and
// placement as its README lists them, values the files hold), regions, and broken copies.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <functional>
#include <sstream>

#include "loader_fixtures.hpp"
#include "vl3/io.hpp"
#include "vl3/render/transfer_function.hpp"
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

// --- plotfiles the tests write: two levels, the fine one covering part of the coarse ---

// A linear density (reproduced exactly by trilinear interpolation on every level, so any
// misplaced level shows) and an embedded-boundary volume fraction: 1 inside a small sphere, 0
// outside, rising across a band that lies inside the fine box, as an AMR code refines where a
// field is sharp. Smooth but not linear, so interpolated coarse cells never give a fine cell's
// exact value. Both levels hold the functions at their cell centres, as averaging down leaves
// them.
double density(const glm::dvec3& p) { return 2.0 * p.x + 3.0 * p.y + 5.0 * p.z; }
double volumeFraction(const glm::dvec3& p) {
  return std::clamp(0.5 + (0.15 - glm::length(p - glm::dvec3(0.5))) / 0.1, 0.0, 1.0);
}

struct FabBox {
  Index3 lo, hi;
};

// A FAB of both fields at cell centres of a level whose cells are `cell` wide.
std::string fabBytes(const FabBox& box, double cell) {
  std::ostringstream out;
  out << "FAB ((8, (64 11 52 0 1 12 0 1023)),(8, (8 7 6 5 4 3 2 1)))((" << box.lo.x << "," << box.lo.y << ","
      << box.lo.z << ") (" << box.hi.x << "," << box.hi.y << "," << box.hi.z << ") (0,0,0)) 2\n";
  std::string bytes = out.str();
  auto append = [&](double v) { bytes.append(reinterpret_cast<const char*>(&v), sizeof v); };
  for (int field = 0; field < 2; ++field)
    for (std::int64_t z = box.lo.z; z <= box.hi.z; ++z)
      for (std::int64_t y = box.lo.y; y <= box.hi.y; ++y)
        for (std::int64_t x = box.lo.x; x <= box.hi.x; ++x) {
          const glm::dvec3 centre = (glm::dvec3(x, y, z) + 0.5) * cell;
          append(field == 0 ? density(centre) : volumeFraction(centre));
        }
  return bytes;
}

std::string cellHeader(const FabBox& box) {
  std::ostringstream out;
  out << "1\n1\n2\n0\n(1 0\n((" << box.lo.x << "," << box.lo.y << "," << box.lo.z << ") (" << box.hi.x << ","
      << box.hi.y << "," << box.hi.z << ") (0,0,0))\n)\n1\nFabOnDisk: Cell_D_00000 0\n\n1,2\n0,0,\n1,2\n9,1,\n";
  return out.str();
}

// `ratios`: the Header's ratio line ("2" as AMReX writes it for two levels, "2 2" one per level).
std::string writePlotfile(const std::string& name, const std::string& ratios,
                          const std::function<void(std::string&)>& edit = {}) {
  const std::string folder = test::temporaryPath(name);
  fs::remove_all(folder);
  fs::create_directories(folder + "/Level_0");
  fs::create_directories(folder + "/Level_1");
  const FabBox coarse{Index3(0), Index3(7)}, fine{Index3(4), Index3(11)};
  std::string header = "HyperCLaw-V1.1\n2\ndensity\nvfrac\n3\n0.5\n1\n0 0 0\n1 1 1\n" + ratios +
                       "\n((0,0,0) (7,7,7) (0,0,0)) ((0,0,0) (15,15,15) (0,0,0))\n0 0\n0.125 0.125 0.125\n"
                       "0.0625 0.0625 0.0625\n0\n0\n0 1 0.5\n0\n0 1\n0 1\n0 1\nLevel_0/Cell\n1 1 0.5\n0\n"
                       "0.25 0.75\n0.25 0.75\n0.25 0.75\nLevel_1/Cell\n";
  if (edit) edit(header);
  test::writeFile(folder + "/Header", header);
  test::writeFile(folder + "/Level_0/Cell_H", cellHeader(coarse));
  test::writeFile(folder + "/Level_0/Cell_D_00000", fabBytes(coarse, 0.125));
  test::writeFile(folder + "/Level_1/Cell_H", cellHeader(fine));
  test::writeFile(folder + "/Level_1/Cell_D_00000", fabBytes(fine, 0.0625));
  return folder;
}

TEST(AmrexPlotfile, BothRatioLineFormsReadTheSameHierarchy) {
  const std::string amrexForm = writePlotfile("plt_ratio_finest", "2");
  const std::string perLevel = writePlotfile("plt_ratio_per_level", "2 2");
  for (const char* field : {"density", "vfrac"}) {
    const Volume a = loadArray(amrexForm, field), b = loadArray(perLevel, field);
    ASSERT_NE(a.sparse(), nullptr);
    EXPECT_EQ(a.dims(), Index3(16));
    EXPECT_EQ(a.sparse()->levels().size(), 2u);
    EXPECT_EQ(test::allValues(densify(a)), test::allValues(densify(b))) << field;
  }
  EXPECT_TRUE(notesMention(describeFile(perLevel), "level 1: 1 boxes"));
}

TEST(AmrexPlotfile, TheFineBoxWinsWhereItCoversAndLevelsArePlacedExactly) {
  const std::string path = writePlotfile("plt_partial", "2 2");
  const Volume fraction = densify(loadArray(path, "vfrac"));
  // Lattice point g is the centre of finest cell g: in the band, inside the fine box (cells
  // 4..11), the fine cell's own value, exactly; far outside it, level 0's zero.
  auto fineCell = [](const Index3& g) {
    return static_cast<double>(static_cast<float>(volumeFraction((glm::dvec3(g) + 0.5) * 0.0625)));
  };
  for (const Index3 g : {Index3(5, 8, 8), Index3(8, 8, 10), Index3(6, 6, 8), Index3(10, 9, 7)}) {
    EXPECT_GT(fineCell(g), 0.0);
    EXPECT_LT(fineCell(g), 1.0);
    EXPECT_EQ(fraction.value(g.x, g.y, g.z), fineCell(g));
  }
  for (const Index3 g : {Index3(1, 8, 8), Index3(14, 3, 3), Index3(8, 13, 8)})
    EXPECT_EQ(fraction.value(g.x, g.y, g.z), 0.0);
  const Volume v = loadArray(path, "density");
  const Geometry& g = v.geometry();
  for (const Index3 point : {Index3(1, 1, 1), Index3(5, 6, 7), Index3(10, 4, 11), Index3(14, 9, 2)}) {
    const glm::dvec3 world = g.origin + glm::dvec3(point) * g.spacing;
    EXPECT_NEAR(v.sparse()->pointValue(point), density(world), 2e-5) << point.x << " " << point.y << " " << point.z;
  }
}

// Stated tolerance (docs/sparse.md): within 0.03 per channel and 55 dB of the dense finest sampling.
TEST(AmrexPlotfile, AWrittenPlotfileRendersAsItsDenseFinestSampling) {
  const Volume amr = loadArray(writePlotfile("plt_render", "2"), "vfrac");
  const Volume dense = densify(amr);
  const TransferFunction tf({{0.0, {0.1, 0.3, 1.0}}, {1.0, {1.0, 0.6, 0.1}}}, {{0.0, 0.0}, {0.6, 0.5}, {1.0, 0.05}},
                            std::nullopt);
  for (const auto& [name, camera] : test::standardCameras(dense.geometry())) {
    const Image expected = test::renderVolume("reference", dense, camera, tf, 48, 40, 0.8, 1, 1.0);
    ASSERT_TRUE(test::showsSomething(expected, 20)) << name;
    const auto error =
        test::compareImages(expected, test::renderVolume("reference", amr, camera, tf, 48, 40, 0.8, 1, 1.0));
    EXPECT_LE(error.maxAbsFloat, 0.03) << name;
    EXPECT_GE(error.psnr, 55.0) << name;
  }
}

TEST(AmrexPlotfile, AHeaderThatContradictsItselfIsRefusedWithItsLine) {
  auto refusedAt = [](const std::string& name, const std::string& ratios, const std::function<void(std::string&)>& edit,
                      const std::vector<std::string>& words) {
    const std::string folder = writePlotfile(name, ratios, edit);
    test::expectErrorMentioning([&] { loadArray(folder); }, words);
  };
  refusedAt("plt_three_ratios", "2 2 2", {}, {"Header line 10", "3 refinement ratios", "1 (one per level below"});
  refusedAt("plt_no_ratio", "", {}, {"Header line 10", "0 refinement ratios"});
  refusedAt("plt_extra_domain", "2",
            [](std::string& h) { h.replace(h.find(" ((0,0,0) (15"), 1, " ((0,0,0) (1,1,1) (0,0,0)) "); },
            {"Header line 11", "unexpected"});
  refusedAt("plt_one_domain", "2", [](std::string& h) { h.replace(h.find(" ((0,0,0) (15,15,15) (0,0,0))"), 29, ""); },
            {"Header line 11", "a level's domain"});
  refusedAt("plt_corner", "2", [](std::string& h) { h.replace(h.find("0 1\n0 1\n0 1\nLevel_0"), 4, "0 1 9\n"); },
            {"Header line 19", "box corners"});
  refusedAt("plt_ratio_word", "2 x", {}, {"Header line 10", "refinement ratio"});
}

TEST(AmrexPlotfile, CutHeadersAreRefused) {
  const std::string copy = copyOf(kPlotfile, "plt_cut");
  expectTruncationsRefused(copy + "/Header", copy + "/Header", "");
  expectTruncationsRefused(copy + "/Level_2/Cell_H", copy + "/Header", "");
}

}  // namespace
}  // namespace vl3
