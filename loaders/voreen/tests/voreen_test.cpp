// Voreen .vvd headers written by the tests beside their voxels, in the form Voreen and OpenLB
// write (RawData, then Offset and Spacing meta items): the layout against the same bytes read
// as raw with flags, and headers that do not describe the file.
#include <gtest/gtest.h>

#include "loader_fixtures.hpp"

namespace vl3 {
namespace {

using test::load;

const Index3 kDims(5, 3, 2);

std::string volumeElement(const std::string& raw, const std::string& format,
                          const std::string& dims = "5\" y=\"3\" z=\"2") {
  return "<Volume><RawData filename=\"" + raw + "\" format=\"" + format + "\" x=\"" + dims +
         "\" />"
         "<MetaData><MetaItem name=\"Offset\" type=\"Vec3MetaData\"><value x=\"-1.5\" y=\"0\" z=\"2.25\" /></MetaItem>"
         "<MetaItem name=\"Spacing\" type=\"Vec3MetaData\"><value x=\"0.5\" y=\"1\" z=\"2\" /></MetaItem>"
         "<MetaItem name=\"RealWorldMapping\" type=\"RealWorldMappingMetaData\"><value scale=\"1\" offset=\"0\" "
         "unit=\"\" /></MetaItem>"
         "</MetaData></Volume>";
}

std::string document(const std::string& volumes) {
  return "<?xml version=\"1.0\" ?>\n<VoreenData version=\"1\">\n<Volumes>" + volumes + "</Volumes>\n</VoreenData>\n";
}

template <class T>
std::string writeVolume(const std::string& name, const std::string& format) {
  test::writeFile(test::temporaryPath(name + ".raw"), test::packed<T>(test::fixtureValues(kDims), false));
  const std::string path = test::temporaryPath(name + ".vvd");
  test::writeFile(path, document(volumeElement(name + ".raw", format)));
  return path;
}

Volume asRaw(const std::string& name, VoxelType type) {
  LoadOptions options;
  options.dims = kDims;
  options.type = type;
  options.spacing = glm::dvec3(0.5, 1, 2);
  options.origin = glm::dvec3(-1.5, 0, 2.25);
  return load(test::temporaryPath(name + ".raw"), options);
}

TEST(Voreen, TheHeaderDescribesItsRawFile) {
  const std::string path = writeVolume<std::uint16_t>("vvd_uint16", "uint16");
  const Volume v = load(path);
  EXPECT_EQ(v.type(), VoxelType::UInt16);
  EXPECT_EQ(v.geometry().origin, glm::dvec3(-1.5, 0, 2.25));
  test::expectSameVolume(v, asRaw("vvd_uint16", VoxelType::UInt16));
  EXPECT_EQ(test::allValues(v), test::fixtureValues(kDims));
  const Volume floats = load(writeVolume<float>("vvd_float", "float"));
  test::expectSameVolume(floats, asRaw("vvd_float", VoxelType::Float32));
  const Volume bytes = load(writeVolume<std::uint8_t>("vvd_uint8", "uint8"));
  test::expectSameVolume(bytes, asRaw("vvd_uint8", VoxelType::UInt8));
  EXPECT_TRUE(test::notesMention(test::describeFile(path), "Voreen header: voxels in"));
  // A file of several volumes: the first is read, and `vl3 info` says so.
  const std::string several = test::temporaryPath("vvd_two.vvd");
  test::writeFile(several, document(volumeElement("vvd_uint16.raw", "uint16") + volumeElement("other.raw", "float")));
  test::expectSameVolume(load(several), v);
  EXPECT_TRUE(test::notesMention(test::describeFile(several), "the first of 2 volumes"));
}

TEST(Voreen, HeadersThatDoNotDescribeTheFileAreRefused) {
  writeVolume<std::uint16_t>("vvd_bad", "uint16");
  const std::string path = test::temporaryPath("vvd_bad.vvd");
  auto refused = [&](const std::string& text, const std::vector<std::string>& words) {
    test::writeFile(path, text);
    test::expectLoadErrorMentions(path, words);
  };
  refused("<?xml version=\"1.0\" ?>\n<Other/>\n", {"<VoreenData>"});
  refused(document(""), {"<RawData"});
  refused(document(volumeElement("vvd_bad.raw", "Vector3(float)")), {"format", "Vector3(float)"});
  refused(document(volumeElement("vvd_bad.raw", "uint16", "5\" y=\"3")), {"<RawData>", "z"});
  refused(document(volumeElement("vvd_bad.raw", "uint16", "5\" y=\"-3\" z=\"2")), {"<RawData> y"});
  refused(document(volumeElement("vvd_bad.raw", "uint16", "5\" y=\"three\" z=\"2")), {"<RawData> y", "three"});
  std::string badSpacing = document(volumeElement("vvd_bad.raw", "uint16"));
  badSpacing.replace(badSpacing.find("x=\"0.5\""), 7, "x=\"0\"");
  refused(badSpacing, {"Spacing", "positive"});
  refused("<?xml version=\"1.0\" ?>\n<VoreenData version=\"1\">\n<Volumes><Volume>\n", {"XML error at line"});
  refused(document(volumeElement("vvd_bad.raw", "uint32")), {"vvd_bad.raw", "too short"});
  refused(document(volumeElement("nowhere.raw", "uint16")), {"nowhere.raw"});
}

}  // namespace
}  // namespace vl3
