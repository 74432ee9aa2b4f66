// QVis .dat headers written by the tests beside their voxels: the header's layout against the
// same bytes read as raw with flags, byte orders, and headers that do not describe the file.
#include <gtest/gtest.h>

#include "loader_fixtures.hpp"

namespace vl3 {
namespace {

using test::load;

const Index3 kDims(5, 3, 2);

std::string header(const std::string& raw, const std::string& format, const std::string& extra = "") {
  return "ObjectFileName: " + raw + "\nTaggedFileName: ---\nResolution:     5 3 2\nSliceThickness: 0.5 1 2\n" +
         "Format:         " + format + "\nNbrTags:        0\nObjectType:     TEXTURE_VOLUME_OBJECT\n" +
         "ObjectModel:    I\nGridType:       EQUIDISTANT\n" + extra;
}

// Writes NAME.raw (the fixture values as T) and NAME.dat (the header); returns the .dat path.
template <class T>
std::string writeVolume(const std::string& name, const std::string& format, bool bigEndian = false,
                        const std::string& extra = "") {
  test::writeFile(test::temporaryPath(name + ".raw"), test::packed<T>(test::fixtureValues(kDims), bigEndian));
  const std::string path = test::temporaryPath(name + ".dat");
  test::writeFile(path, header(name + ".raw", format, extra));
  return path;
}

Volume asRaw(const std::string& name, VoxelType type, Endian endian = Endian::Little) {
  LoadOptions options;
  options.dims = kDims;
  options.type = type;
  options.endian = endian;
  options.spacing = glm::dvec3(0.5, 1, 2);
  return load(test::temporaryPath(name + ".raw"), options);
}

TEST(Qvis, TheHeaderDescribesItsRawFile) {
  const std::string ushort = writeVolume<std::uint16_t>("qvis_ushort", "USHORT");
  EXPECT_EQ(selectLoader(builtinRegistries(), ushort, {})->name(), "qvis");
  const Volume v = load(ushort);
  EXPECT_EQ(v.type(), VoxelType::UInt16);
  EXPECT_EQ(v.geometry().spacing, glm::dvec3(0.5, 1, 2));
  test::expectSameVolume(v, asRaw("qvis_ushort", VoxelType::UInt16));
  EXPECT_EQ(test::allValues(v), test::fixtureValues(kDims));
  const Volume floats = load(writeVolume<float>("qvis_float", "FLOAT"));
  test::expectSameVolume(floats, asRaw("qvis_float", VoxelType::Float32));
  const Volume bytes = load(writeVolume<std::uint8_t>("qvis_uchar", "UCHAR"));
  test::expectSameVolume(bytes, asRaw("qvis_uchar", VoxelType::UInt8));
  // Both spellings of the byte-order field that writers use.
  for (const char* key : {"Endianness", "Endianess"}) {
    const std::string big = writeVolume<std::uint16_t>("qvis_big", "USHORT", true, std::string(key) + ": BIG_ENDIAN\n");
    test::expectSameVolume(load(big), asRaw("qvis_big", VoxelType::UInt16, Endian::Big));
  }
  EXPECT_TRUE(test::notesMention(test::describeFile(ushort), "QVis header: voxels in"));
}

TEST(Qvis, ABareDatFileIsStillRaw) {
  const std::string path = test::temporaryPath("bare_5x3x2_uint8.dat");
  test::writeFile(path, test::packed<std::uint8_t>(test::fixtureValues(kDims), false));
  EXPECT_EQ(selectLoader(builtinRegistries(), path, {})->name(), "raw");
  EXPECT_EQ(test::allValues(load(path)), test::fixtureValues(kDims));
}

TEST(Qvis, HeadersThatDoNotDescribeTheFileAreRefusedByField) {
  writeVolume<std::uint16_t>("qvis_bad", "USHORT");
  const std::string path = test::temporaryPath("qvis_bad.dat");
  auto refused = [&](const std::string& text, const std::vector<std::string>& words) {
    test::writeFile(path, text);
    test::expectLoadErrorMentions(path, words);
  };
  const std::string good = header("qvis_bad.raw", "USHORT");
  refused("ObjectFileName: qvis_bad.raw\nFormat: USHORT\n", {"'Resolution'"});
  refused(header("qvis_bad.raw", "RGBA8"), {"'Format'", "RGBA8"});
  refused(header("qvis_bad.raw", ""), {"'Format'"});
  refused("ObjectFileName: qvis_bad.raw\nResolution: 5 3\nFormat: USHORT\n", {"'Resolution'", "three"});
  refused("ObjectFileName: qvis_bad.raw\nResolution: 5 0 2\nFormat: USHORT\n", {"'Resolution'"});
  refused("ObjectFileName: qvis_bad.raw\nResolution: 99999999 99999999 99999999\nFormat: USHORT\n", {"Resolution"});
  refused(good + "SliceThickness: 1 -1 1\n", {"given twice"});
  refused("ObjectFileName: qvis_bad.raw\nResolution: 5 3 2\nSliceThickness: 1 -1 1\nFormat: USHORT\n",
          {"'SliceThickness'", "positive"});
  refused(good + "this line has no colon\n", {"line 10", "Key: value"});
  refused(good + "Endianness: MIDDLE\n", {"'Endianness'", "MIDDLE"});
  std::string rgba = good;
  rgba.replace(rgba.find("ObjectModel:    I"), 17, "ObjectModel: RGBA");
  refused(rgba, {"'ObjectModel'", "RGBA"});
  refused(header("missing.raw", "USHORT"), {"missing.raw"});
  refused(header("qvis_bad.raw", "UINT"), {"qvis_bad.raw", "too short"});  // 30 voxels of 4 bytes named
}

}  // namespace
}  // namespace vl3
