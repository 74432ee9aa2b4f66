// NRRD beyond plain scalars: the leading component axis (the real beach.nrrd and written
// 4-axis files), 64-bit types, and space directions with a "none" component entry.
#include <gtest/gtest.h>

#include <sstream>

#include "loader_fixtures.hpp"
#include "vl3/io.hpp"

namespace vl3 {
namespace {

using test::load;

TEST(Nrrd, BeachRgbLeadingComponentAxis) {
  const std::string path = test::sharedData("nrrd/beach.nrrd");
  // Second path: the 30,000-byte payload at the end of the file, read as raw bytes.
  LoadOptions raw;
  raw.loader = "raw";
  raw.dims = Index3(3, 100, 100);
  raw.type = VoxelType::UInt8;
  raw.headerBytes = fileSize(path) - 30000;
  const Volume interleaved = load(path, raw);
  for (int c = 0; c < 3; ++c) {
    LoadOptions options;
    options.component = std::to_string(c);
    const Volume channel = load(path, options);
    ASSERT_EQ(channel.dims(), Index3(100, 100, 2));  // one slice, read as a slab one spacing thick
    EXPECT_EQ(channel.type(), VoxelType::UInt8);
    Volume fromRaw(channel.geometry(), VoxelType::UInt8);
    for (std::int64_t z = 0; z < 2; ++z)
      for (std::int64_t y = 0; y < 100; ++y)
        for (std::int64_t x = 0; x < 100; ++x) {
          ASSERT_EQ(channel.value(x, y, z), interleaved.value(c, x, y));
          fromRaw.setValue(x, y, z, interleaved.value(c, x, y));
        }
    test::expectSameRender(channel, fromRaw);
  }
  const Volume magnitude = load(path);
  EXPECT_EQ(magnitude.type(), VoxelType::Float32);
  EXPECT_NEAR(magnitude.value(10, 20, 0),
              std::sqrt(std::pow(interleaved.value(0, 10, 20), 2) + std::pow(interleaved.value(1, 10, 20), 2) +
                        std::pow(interleaved.value(2, 10, 20), 2)),
              1e-3);
}

TEST(Nrrd, FourAxisGzipWithKindsAndSpaceDirections) {
  const Index3 dims(4, 3, 2);
  const auto values = test::fixtureValues(dims);
  std::vector<double> tuples;
  for (double v : values) tuples.insert(tuples.end(), {v, -v, 2 * v});
  std::ostringstream header;
  header << "NRRD0005\ntype: short\ndimension: 4\nsizes: 3 4 3 2\nkinds: 3-vector domain domain domain\n"
         << "space: right-anterior-superior\nspace directions: none (0.5,0,0) (0,2,0) (0,0,3)\n"
         << "space origin: (1,2,3)\nendian: big\nencoding: gzip\n\n";
  const std::string path = test::temporaryPath("vectors.nrrd");
  test::writeFile(path, header.str() + test::zlibCompress(test::packed<std::int16_t>(tuples, true)));
  LoadOptions second;
  second.component = "1";
  const Volume v = load(path, second);
  EXPECT_EQ(v.dims(), dims);
  EXPECT_EQ(v.type(), VoxelType::Int16);
  EXPECT_EQ(v.geometry().spacing, glm::dvec3(0.5, 2, 3));
  EXPECT_EQ(v.geometry().origin, glm::dvec3(1, 2, 3));
  const auto got = test::allValues(v);
  for (std::size_t i = 0; i < values.size(); ++i) ASSERT_EQ(got[i], -values[i]);
}

TEST(Nrrd, SixtyFourBitIntegersBecomeDoubles) {
  const Index3 dims(3, 3, 3);
  auto values = test::fixtureValues(dims);
  for (auto& v : values) v = v * 1e9;
  const std::string data = test::temporaryPath("int64.raw");
  test::writeFile(data, test::packed<std::int64_t>(values, false));
  const std::string path = test::temporaryPath("int64.nhdr");
  test::writeFile(path,
                  "NRRD0004\ntype: int64\ndimension: 3\nsizes: 3 3 3\nendian: little\nencoding: raw\n"
                  "data file: int64.raw\n");
  const Volume v = load(path);
  EXPECT_EQ(v.type(), VoxelType::Float64);
  EXPECT_EQ(test::allValues(v), values);
}

TEST(Nrrd, DataFileFormatsMustHoldOneNumber) {
  const std::string path = test::temporaryPath("format.nhdr");
  test::writeFile(path,
                  "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
                  "data file: slice%s.raw 1 2 1\n");
  test::expectErrorMentioning([&] { load(path); }, {"format.nhdr", "data file", "%d"});
}

// A backwards space direction (as in LPS files) must not mirror the volume: the voxels are
// reordered so every one keeps its world position.
TEST(Nrrd, BackwardSpaceDirectionsAreReordered) {
  const Index3 dims(4, 3, 2);
  const auto values = test::fixtureValues(dims);
  const std::string data = test::temporaryPath("lps.raw");
  test::writeFile(data, test::packed<std::uint8_t>(values, false));
  const std::string forwards = test::temporaryPath("forwards.nhdr"), backwards = test::temporaryPath("backwards.nhdr");
  const std::string common =
      "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nspace: left-posterior-superior\n"
      "encoding: raw\ndata file: lps.raw\nspace origin: (10,20,30)\n";
  test::writeFile(forwards, common + "space directions: (0.5,0,0) (0,2,0) (0,0,3)\n");
  test::writeFile(backwards, common + "space directions: (-0.5,0,0) (0,2,0) (0,0,-3)\n");
  const Volume f = test::load(forwards), b = test::load(backwards);
  EXPECT_EQ(f.geometry().origin, glm::dvec3(10, 20, 30));
  // Voxel (i, j, k) of the file sits at (10 - 0.5 i, 20 + 2 j, 30 - 3 k).
  EXPECT_EQ(b.geometry().origin, glm::dvec3(10 - 0.5 * 3, 20, 30 - 3 * 1));
  EXPECT_EQ(b.geometry().spacing, glm::dvec3(0.5, 2, 3));
  for (std::int64_t z = 0; z < 2; ++z)
    for (std::int64_t y = 0; y < 3; ++y)
      for (std::int64_t x = 0; x < 4; ++x) ASSERT_EQ(b.value(x, y, z), f.value(3 - x, y, 1 - z));
  // Oblique directions: the image's own axes, spacing from their lengths.
  const std::string oblique = test::temporaryPath("oblique.nhdr");
  test::writeFile(oblique, common + "space directions: (0.6,0.8,0) (-0.8,0.6,0) (0,0,2)\n");
  const Volume o = test::load(oblique);
  EXPECT_NEAR(o.geometry().spacing.x, 1.0, 1e-12);
  EXPECT_NEAR(o.geometry().origin.x, 10 * 0.6 + 20 * 0.8, 1e-12);
  EXPECT_EQ(test::allValues(o), values);
}

}  // namespace
}  // namespace vl3
