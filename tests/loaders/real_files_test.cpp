// Loaders against the real files in ../shared/data (dims, spacing and value
// ranges as listed in its README) and against the small fixtures in tests/data.
#include <gtest/gtest.h>

#include "test_support.hpp"
#include "vl3/io.hpp"

namespace vl3 {
namespace {

Volume load(const std::string& path, const LoadOptions& options = {}) {
  return loadVolume(builtinRegistries(), path, options);
}

void expectVolume(const Volume& v, Index3 dims, VoxelType type, glm::dvec3 spacing, double lo, double hi) {
  EXPECT_EQ(v.dims(), dims);
  EXPECT_EQ(v.type(), type);
  for (int a = 0; a < 3; ++a) EXPECT_DOUBLE_EQ(v.geometry().spacing[a], spacing[a]) << "axis " << a;
  const ValueRange r = computeRange(v);
  EXPECT_EQ(r.min, lo);
  EXPECT_EQ(r.max, hi);
}

TEST(RealFiles, NucleonNrrdDetachedHeader) {
  expectVolume(load(test::sharedData("raw/nucleon/nucleon.nrrd")), {41, 41, 41}, VoxelType::UInt8, {1, 1, 1}, 0, 249);
}

TEST(RealFiles, NucleonRawWithFlagsEqualsTheHeaderRead) {
  LoadOptions options;
  options.dims = Index3(41, 41, 41);
  options.type = VoxelType::UInt8;
  const Volume raw = load(test::sharedData("raw/nucleon/nucleon.raw"), options);
  const Volume viaHeader = load(test::sharedData("raw/nucleon/nucleon.nrrd"));
  ASSERT_EQ(raw.byteSize(), viaHeader.byteSize());
  EXPECT_TRUE(std::equal(raw.bytes(), raw.bytes() + raw.byteSize(), viaHeader.bytes()));
}

TEST(RealFiles, HeadMRVolumeMetaImage) {
  expectVolume(load(test::sharedData("raw/HeadMRVolume/HeadMRVolume.mhd")), {48, 62, 42}, VoxelType::UInt8, {4, 4, 4},
               0, 255);
}

TEST(RealFiles, HeadsqMultiFileNrrdInt16LittleEndian) {
  const Volume v = load(test::sharedData("raw/headsq/quarter.nhdr"));
  expectVolume(v, {64, 64, 93}, VoxelType::Int16, {3.2, 3.2, 1.5}, 0, 3926);
  // Slice 47 is file quarter.47: its first voxel is the first int16 of that file.
  const auto bytes = readFileBytes(test::sharedData("raw/headsq/quarter.47"), 0, 2);
  const auto first = static_cast<std::int16_t>(std::to_integer<int>(bytes[0]) | (std::to_integer<int>(bytes[1]) << 8));
  EXPECT_EQ(v.value(0, 0, 46), first);
}

TEST(RealFiles, HeadsqReadAsBigEndianIsDifferent) {
  LoadOptions options;
  options.dims = Index3(64, 64, 1);
  options.type = VoxelType::Int16;
  options.endian = Endian::Big;
  const Volume big = load(test::sharedData("raw/headsq/quarter.47"), options);
  options.endian = Endian::Little;
  const Volume little = load(test::sharedData("raw/headsq/quarter.47"), options);
  EXPECT_LE(computeRange(little).max, 3926);
  EXPECT_GT(computeRange(big).max, 3926);
}

TEST(RealFiles, BrainProtonDensityThinVolume) {
  expectVolume(load(test::sharedData("raw/BrainProtonDensity3Slices/BrainProtonDensity3Slices.mha")), {181, 217, 3},
               VoxelType::UInt8, {1, 1, 1}, 0, 250);
}

TEST(Fixtures, BigEndianInt16ThroughNrrdAndMetaImage) {
  for (const char* name : {"ramp_int16_be.nhdr", "ramp_int16_be.mhd"}) {
    const Volume v = load(test::testData(name));
    expectVolume(v, {4, 3, 2}, VoxelType::Int16, {0.5, 1, 2}, 0, 2300);
    EXPECT_EQ(v.value(3, 2, 1), 2300) << name;
    EXPECT_EQ(v.value(1, 1, 0), 500) << name;
  }
}

TEST(Fixtures, AttachedGzipNrrdAndLocalMha) {
  const Volume gz = load(test::testData("ramp_float_gzip.nrrd"));
  expectVolume(gz, {4, 3, 2}, VoxelType::Float32, {1, 1, 1}, 0, 5.75);
  EXPECT_EQ(gz.value(2, 1, 1), (2 + 4 * 1 + 12 * 1) / 4.0);
  const Volume mha = load(test::testData("ramp_uint16.mha"));
  expectVolume(mha, {4, 3, 2}, VoxelType::UInt16, {1, 1, 1}, 0, 23000);
}

TEST(Fixtures, SyntheticSources) {
  const Volume field = load("synthetic:field:12x10x8:float32");
  EXPECT_EQ(field.dims(), Index3(12, 10, 8));
  EXPECT_EQ(field.type(), VoxelType::Float32);
  EXPECT_GE(computeRange(field).min, 0.0);
  EXPECT_LE(computeRange(field).max, 1.0);
  EXPECT_EQ(load("synthetic:marschner-lobb:16").dims(), Index3(16, 16, 16));
  EXPECT_EQ(load("synthetic:marschner-lobb:16:uint16").type(), VoxelType::UInt16);
}

}  // namespace
}  // namespace vl3
