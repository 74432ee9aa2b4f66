// Raw files described by their names (NAME_XxYxZ_TYPE.raw): every type the convention uses,
// flags that override the name, and names or sizes that do not describe the file.
#include <gtest/gtest.h>

#include "loader_fixtures.hpp"

namespace vl3 {
namespace {

using test::load;

std::string packedAs(VoxelType type, const std::vector<double>& values) {
  switch (type) {
    case VoxelType::UInt8:
      return test::packed<std::uint8_t>(values, false);
    case VoxelType::UInt16:
      return test::packed<std::uint16_t>(values, false);
    case VoxelType::Int16:
      return test::packed<std::int16_t>(values, false);
    case VoxelType::Float32:
      return test::packed<float>(values, false);
    default:
      return test::packed<double>(values, false);
  }
}

TEST(RawName, DimsAndTypeComeFromTheName) {
  const Index3 dims(5, 3, 2);
  const auto values = test::fixtureValues(dims);
  for (const VoxelType type :
       {VoxelType::UInt8, VoxelType::UInt16, VoxelType::Int16, VoxelType::Float32, VoxelType::Float64}) {
    const std::string path = test::temporaryPath("ramp_5x3x2_" + std::string(voxelTypeName(type)) + ".raw");
    test::writeFile(path, packedAs(type, values));
    const Volume v = load(path);
    EXPECT_EQ(v.dims(), dims) << path;
    EXPECT_EQ(v.type(), type) << path;
    EXPECT_EQ(test::allValues(v), values) << path;
    EXPECT_TRUE(test::notesMention(test::describeFile(path), "from the file name's 5x3x2_")) << path;
  }
}

TEST(RawName, FlagsOverrideTheName) {
  const std::string path = test::temporaryPath("bonsai_5x3x2_uint16.raw");
  const auto values = test::fixtureValues(Index3(5, 3, 2));
  test::writeFile(path, test::packed<std::uint16_t>(values, false));
  LoadOptions bytes;
  bytes.type = VoxelType::UInt8;
  bytes.dims = Index3(10, 3, 2);
  const Volume v = load(path, bytes);
  EXPECT_EQ(v.dims(), Index3(10, 3, 2));
  EXPECT_EQ(v.type(), VoxelType::UInt8);
  EXPECT_EQ(v.value(0, 0, 0), static_cast<double>(static_cast<std::uint16_t>(values[0]) & 0xff));
  LoadOptions bigEndian;  // the name's layout, another flag beside it
  bigEndian.endian = Endian::Big;
  EXPECT_EQ(load(path, bigEndian).value(1, 0, 0),
            static_cast<double>(__builtin_bswap16(static_cast<std::uint16_t>(values[1]))));
  LoadOptions otherDims;  // --dims alone: the name's type with the flag's dims
  otherDims.dims = Index3(3, 5, 2);
  EXPECT_EQ(load(path, otherDims).dims(), Index3(3, 5, 2));
  EXPECT_EQ(load(path, otherDims).type(), VoxelType::UInt16);
}

TEST(RawName, ANameWithoutALayoutOrAWrongSizeIsRefusedNamingBoth) {
  const std::string plain = test::temporaryPath("scan.raw");
  test::writeFile(plain, std::string(30, '\0'));
  test::expectLoadErrorMentions(plain, {"--dims", "--type", "NAME_XxYxZ_TYPE.raw"});
  for (const char* name : {"scan_5x3_uint8.raw", "scan_5x3x2_uint7.raw", "5x3x2_uint8.raw", "scan_0x3x2_uint8.raw"}) {
    const std::string path = test::temporaryPath(name);
    test::writeFile(path, std::string(30, '\0'));
    test::expectLoadErrorMentions(path, {"NAME_XxYxZ_TYPE.raw"});
  }
  const std::string shortFile = test::temporaryPath("scan_5x3x2_uint16.raw");
  test::writeFile(shortFile, std::string(30, '\0'));  // 60 bytes named
  test::expectLoadErrorMentions(shortFile, {"30 bytes", "from the file name's 5x3x2_uint16", "60", "too short"});
  const std::string huge = test::temporaryPath("scan_999999999x999999999x999999999_float64.raw");
  test::writeFile(huge, std::string(30, '\0'));
  test::expectLoadErrorMentions(huge, {"999999999"});
}

}  // namespace
}  // namespace vl3
