// Region reads (what each MPI rank does for its block): voxels [lo, hi] read by
// offset equal the same voxels of the whole volume, for every loader that offers them.
#include <gtest/gtest.h>

#include <string>
#include <tuple>

#include "test_support.hpp"
#include "vl3/loaders/sparse_loader.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {
namespace {

void expectRegionMatches(const std::string& path, const LoadOptions& options, const Index3& lo, const Index3& hi) {
  const auto loader = selectLoader(builtinRegistries(), path, options);
  const auto info = loader->probe(path, options);
  ASSERT_TRUE(info.has_value()) << path;
  const Volume whole = loader->load(path, options);
  EXPECT_EQ(info->geometry.dims, whole.dims());
  EXPECT_EQ(info->type, whole.type());
  const Volume region = loader->loadRegion(path, options, lo, hi);
  ASSERT_EQ(region.dims(), hi - lo + Index3(1));
  for (int a = 0; a < 3; ++a)
    EXPECT_DOUBLE_EQ(region.geometry().origin[a], whole.geometry().origin[a] + lo[a] * whole.geometry().spacing[a]);
  for (std::int64_t z = 0; z < region.dims().z; ++z)
    for (std::int64_t y = 0; y < region.dims().y; ++y)
      for (std::int64_t x = 0; x < region.dims().x; ++x)
        ASSERT_EQ(region.value(x, y, z), whole.value(lo.x + x, lo.y + y, lo.z + z))
            << path << " at " << x << "," << y << "," << z;
}

TEST(Regions, RawNrrdMetaImageAndSynthetic) {
  LoadOptions raw;
  raw.dims = Index3(41, 41, 41);
  raw.type = VoxelType::UInt8;
  expectRegionMatches(test::sharedData("raw/nucleon/nucleon.raw"), raw, {3, 10, 20}, {40, 25, 33});
  expectRegionMatches(test::sharedData("raw/headsq/quarter.nhdr"), {}, {5, 7, 40}, {60, 50, 92});  // 93 files
  expectRegionMatches(test::sharedData("raw/HeadMRVolume/HeadMRVolume.mhd"), {}, {0, 0, 0}, {20, 61, 10});
  expectRegionMatches(test::testData("ramp_int16_be.nhdr"), {}, {1, 1, 0}, {3, 2, 1});
  expectRegionMatches("synthetic:marschner-lobb:24", {}, {4, 0, 9}, {23, 11, 15});
  expectRegionMatches("synthetic:field:20x18x16:float32", {}, {0, 3, 2}, {9, 17, 15});
}

// Sparse loaders build only the window of the lattice that a region's samples read (an MPI
// rank's memory follows its block): its page tables cover that window, not the whole grid.
TEST(Regions, SparseLoadersBuildOnlyTheWindowARegionReads) {
  std::vector<std::tuple<std::string, Index3, Index3>> cases = {
      {"synthetic:sparse:96", Index3(20, 30, 10), Index3(70, 80, 60)}};
  if (test::loaderCompiled("openvdb"))  // 112 x 224 x 113 points
    cases.emplace_back(test::sharedData("vdb/smoke.vdb"), Index3(30, 60, 20), Index3(80, 150, 90));
  for (const auto& [path, lo, hi] : cases) {
    expectRegionMatches(path, {}, lo, hi);
    const auto loader = selectLoader(builtinRegistries(), path, {});
    const Volume whole = loader->load(path, {});
    const Volume region = loader->loadRegion(path, {}, lo, hi);
    ASSERT_NE(region.sparse(), nullptr) << path;
    const LatticeWindow window = latticeWindow(whole.dims(), lo, hi);
    // The first page whose points, one wider, reach lo: floor((lo - 2) / 8).
    EXPECT_EQ(window.origin, (lo - Index3(2)) / Index3(8) * Index3(8)) << path;
    EXPECT_EQ(region.sparse()->geometry().dims, window.dims) << path;
    EXPECT_EQ(region.sparseOffset(), lo - window.origin) << path;
    EXPECT_LT(region.sparse()->pageCount(), whole.sparse()->pageCount() / 4) << path;
  }
}

TEST(Regions, CompressedDataCannotBeReadByRegion) {
  const std::string path = test::testData("ramp_float_gzip.nrrd");
  EXPECT_FALSE(selectLoader(builtinRegistries(), path, {})->probe(path, {}).has_value());
}

}  // namespace
}  // namespace vl3
