// The OpenVDB loader against the real .vdb files of ../shared/data (grids, classes, voxel
// sizes and boxes as its README lists them), the refusals, and sparse-vs-dense rendering.
#include <gtest/gtest.h>
#include <openvdb/openvdb.h>

#include <filesystem>
#include <fstream>

#include "loader_fixtures.hpp"
#include "vl3/io.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {
namespace {

using test::load;
using test::notesMention;

FileDescription describe(const std::string& path) { return test::describeFile(path); }

TEST(OpenVdb, SmokeIsAHalfFloatFogVolumeKeptSparse) {
  const std::string path = test::sharedData("vdb/smoke.vdb");
  const Volume v = load(path);
  ASSERT_NE(v.sparse(), nullptr);
  // Active box (1,2,1) -> (111,223,112), placed from the leaf corner (0,0,0) below it.
  EXPECT_EQ(v.dims(), Index3(112, 224, 113));
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(v.geometry().spacing[a], 0.476, 5e-4);
  const ValueRange range = computeRange(v);
  EXPECT_EQ(range.min, 0.0);
  EXPECT_GT(range.max, 1.0);
  // 1.05 M active voxels in 8^3 leaves: at least 1.05M / 512 bricks, and fewer bytes than dense.
  EXPECT_GE(v.sparse()->brickCount(), 1049275 / 512);
  EXPECT_LT(v.storageBytes(), static_cast<std::size_t>(4 * v.voxelCount()));
  const FileDescription d = describe(path);
  ASSERT_EQ(d.arrays.size(), 1u);
  EXPECT_EQ(d.chosen, "density");
  EXPECT_NE(d.arrays[0].type.find("fog volume"), std::string::npos);
  EXPECT_TRUE(notesMention(d, "half"));
}

TEST(OpenVdb, BloscSphereReadsWithItsBox) {
  const Volume v = load(test::sharedData("vdb/sphere_fog_blosc.vdb"));
  // Active box (-5,-4,-5) -> (5,4,5) from the leaf corner (-8,-8,-8); voxel size 0.2.
  EXPECT_EQ(v.dims(), Index3(14, 13, 14));
  EXPECT_NEAR(v.geometry().spacing.x, 0.2, 1e-7);  // stored as float in the file
  EXPECT_NEAR(v.geometry().origin.x, -8 * 0.2, 1e-6);
  EXPECT_EQ(computeRange(v).max, 1.0);
  EXPECT_GT(v.value(8, 8, 8), 0.5);  // VDB index (0,0,0): the sphere's centre
}

TEST(OpenVdb, LevelSetBecomesFogWithItsInsideAtOne) {
  const std::string path = test::sharedData("vdb/sphere_levelset.vdb");
  const Volume v = load(path);
  EXPECT_EQ(v.dims(), Index3(127, 127, 127));  // (-62..62) from the leaf corner -64
  EXPECT_NEAR(v.geometry().spacing.x, 0.05, 1e-7);
  EXPECT_EQ(v.value(64, 64, 64), 1.0);  // the centre, deep inside
  EXPECT_EQ(v.value(2, 2, 2), 0.0);     // a corner of the box, outside
  const ValueRange range = computeRange(v);
  EXPECT_EQ(range.min, 0.0);
  EXPECT_EQ(range.max, 1.0);
  EXPECT_TRUE(notesMention(describe(path), "sdfToFogVolume"));
}

TEST(OpenVdb, PointGridsAreRefusedNamingWhatTheFileHolds) {
  for (const char* file : {"vdb/points.vdb", "vdb/sphere_points.vdb"})
    test::expectErrorMentioning([&] { load(test::sharedData(file)); }, {"no scalar grid", "points", "ptdataidx32"});
}

TEST(OpenVdb, AnUnknownGridNameListsTheGrids) {
  LoadOptions options;
  options.array = "temperature";
  test::expectErrorMentioning([&] { load(test::sharedData("vdb/smoke.vdb"), options); }, {"temperature", "density"});
}

// As Houdini exports them: three float grids all named `density` (each a cube of value i + 1,
// 8, 16 and 24 voxels wide) and a vector grid after them.
std::string writeRepeatedNames() {
  openvdb::initialize();
  openvdb::GridPtrVec grids;
  for (int i = 0; i < 3; ++i) {
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("density");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
    auto accessor = grid->getAccessor();
    const int side = 8 * (i + 1);
    for (int z = 0; z < side; ++z)
      for (int y = 0; y < side; ++y)
        for (int x = 0; x < side; ++x) accessor.setValue(openvdb::Coord(x, y, z), static_cast<float>(i + 1));
    grids.push_back(grid);
  }
  auto velocity = openvdb::Vec3SGrid::create();
  velocity->setName("vel");
  velocity->getAccessor().setValue(openvdb::Coord(0), openvdb::Vec3s(1, 0, 0));
  grids.push_back(velocity);
  const std::string path = test::temporaryPath("three_densities.vdb");
  openvdb::io::File(path).write(grids);
  return path;
}

TEST(OpenVdb, RepeatedGridNamesAreChosenByTheirPlace) {
  const std::string path = writeRepeatedNames();
  auto withGrid = [](const std::string& grid) {
    LoadOptions options;
    options.array = grid;
    return options;
  };
  const Volume first = load(path);
  EXPECT_EQ(first.dims(), Index3(8));
  EXPECT_EQ(first.sparse()->pointValue(Index3(3)), 1.0);
  const Volume second = load(path, withGrid("#1"));
  EXPECT_EQ(second.dims(), Index3(16));
  EXPECT_EQ(second.sparse()->pointValue(Index3(3)), 2.0);
  const Volume third = load(path, withGrid("2"));  // no grid is named "2": a number is a place
  EXPECT_EQ(third.dims(), Index3(24));
  EXPECT_EQ(third.sparse()->pointValue(Index3(20)), 3.0);
  EXPECT_EQ(load(path, withGrid("density")).dims(), Index3(8));  // a name: the first of that name
  test::expectErrorMentioning([&] { load(path, withGrid("#4")); }, {"4 grids", "#0 to #3", "#3 vel"});
  test::expectErrorMentioning([&] { load(path, withGrid("#3")); }, {"grid #3 'vel'", "not a scalar grid"});
  test::expectErrorMentioning([&] { load(path, withGrid("#x")); }, {"no grid named '#x'"});

  const FileDescription d = test::describeFile(path);
  ASSERT_EQ(d.arrays.size(), 4u);
  EXPECT_EQ(d.chosenIndex, 0);
  ASSERT_TRUE(d.activeVoxels.has_value());
  EXPECT_EQ(*d.activeVoxels, 512);
  ASSERT_EQ(d.arrays[1].details.size(), 3u);
  EXPECT_EQ(d.arrays[1].details[0], "class fog volume, value type float, 4096 active voxels");
  EXPECT_EQ(d.arrays[1].details[1], "index box (0, 0, 0) .. (15, 15, 15)");
  EXPECT_EQ(d.arrays[1].details[2], "world box (0, 0, 0) .. (7.5, 7.5, 7.5)");
  EXPECT_TRUE(notesMention(d, "3 grids are named 'density': #0 is read"));
  LoadOptions options;
  options.array = "#2";
  EXPECT_EQ(selectLoader(builtinRegistries(), path, options)->describe(path, options).chosenIndex, 2);
}

TEST(OpenVdb, TruncatedAndCorruptFilesGiveErrors) {
  const std::string source = test::sharedData("vdb/smoke.vdb");
  std::ifstream in(source, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const std::size_t keep : {std::size_t{3}, std::size_t{200}, bytes.size() / 2}) {
    const std::string path = test::temporaryPath("truncated_" + std::to_string(keep) + ".vdb");
    std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(keep));
    test::expectErrorMentioning([&] { load(path); }, {path});
    std::filesystem::remove(path);
  }
}

TEST(OpenVdb, SmokeRendersAsItsDensifiedVolume) {
  const Volume sparse = load(test::sharedData("vdb/smoke.vdb"));
  const Volume dense = densify(*sparse.sparse());
  const ValueRange range = computeRange(sparse);
  const TransferFunction tf = TransferFunction::ramp(range.min, range.max, 0.6);
  const Camera camera = test::standardCameras(dense.geometry()).front().camera;
  for (const std::string& backend : test::availableBackends()) {  // the sanitizer build has only some
    if (backend != "tbb" && backend != "reference") continue;
    const Image a = test::renderVolume(backend, dense, camera, tf, 48, 64, 1.0, 1, 1.0);
    const Image b = test::renderVolume(backend, sparse, camera, tf, 48, 64, 1.0, 1, 1.0);
    EXPECT_LE(test::compareImages(a, b).maxAbsFloat, 1e-5) << backend;
  }
}

}  // namespace
}  // namespace vl3
