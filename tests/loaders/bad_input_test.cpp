// Bad input: every malformed file gives a vl3::Error whose message names the file
// and what was wrong, and never a crash.
#include <gtest/gtest.h>

#include "test_support.hpp"
#include "vl3/error.hpp"

namespace vl3 {
namespace {

// The message of the error that loading `path` raises ("" when it loads).
std::string loadError(const std::string& path, const LoadOptions& options = {}) {
  try {
    loadVolume(builtinRegistries(), path, options);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

void expectMentions(const std::string& message, const std::vector<std::string>& words) {
  ASSERT_FALSE(message.empty()) << "expected an error";
  for (const auto& word : words) EXPECT_NE(message.find(word), std::string::npos) << "'" << word << "' in: " << message;
}

LoadOptions raw4x4x4() {
  LoadOptions options;
  options.dims = Index3(4, 4, 4);
  options.type = VoxelType::UInt8;
  return options;
}

TEST(BadInput, MissingFile) { expectMentions(loadError(test::testData("nope.nhdr")), {"nope.nhdr", "not found"}); }

TEST(BadInput, FileShorterOrLongerThanDims) {
  expectMentions(loadError(test::testData("bad/truncated.raw"), raw4x4x4()),
                 {"truncated.raw", "60", "64", "too short"});
  expectMentions(loadError(test::testData("bad/too_long.raw"), raw4x4x4()), {"too_long.raw", "70", "64", "too long"});
  expectMentions(loadError(test::testData("bad/short_header.nhdr")), {"ramp_int16_be.raw", "48", "72", "too short"});
}

TEST(BadInput, UnknownType) {
  expectMentions(loadError(test::testData("bad/wrong_type.nhdr")), {"wrong_type.nhdr", "type", "quaternion"});
}

TEST(BadInput, ZeroNegativeAndOverflowingDims) {
  expectMentions(loadError(test::testData("bad/zero_dims.nhdr")), {"zero_dims.nhdr", "dimension y is 0"});
  expectMentions(loadError(test::testData("bad/negative_dims.mhd")), {"negative_dims.mhd", "dimension y is -4"});
  expectMentions(loadError(test::testData("bad/overflow_dims.nhdr")), {"overflow_dims.nhdr", "overflow"});
}

TEST(BadInput, HeaderPointsToMissingDataFile) {
  expectMentions(loadError(test::testData("bad/missing_datafile.nhdr")),
                 {"missing_datafile.nhdr", "missing.raw", "not found"});
}

TEST(BadInput, UnrecognisedFormatAndRawWithoutDims) {
  expectMentions(loadError(test::testData("bad/not_a_volume.txt")), {"not_a_volume.txt", "--dims"});
  LoadOptions noType;
  noType.dims = Index3(4, 4, 4);
  expectMentions(loadError(test::testData("bad/truncated.raw"), noType), {"truncated.raw", "--type"});
}

TEST(BadInput, BadSyntheticSources) {
  expectMentions(loadError("synthetic:blob:8"), {"synthetic:blob", "unknown synthetic volume"});
  expectMentions(loadError("synthetic:field:0"), {"synthetic:field:0", "dimension x is 0"});
  expectMentions(loadError("synthetic:field"), {"expected synthetic:NAME:SIZE"});
}

TEST(BadInput, TransferFunctionFiles) {
  auto tfError = [](const std::string& name) {
    try {
      TransferFunction::fromFile(test::testData(name));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  expectMentions(tfError("bad/unsorted_tf.json"), {"unsorted_tf.json", "not sorted"});
  expectMentions(tfError("bad/range_tf.json"), {"range_tf.json", "outside [0, 1]"});
  expectMentions(tfError("bad/bad_json.json"), {"bad_json.json", "not valid JSON"});
}

}  // namespace
}  // namespace vl3
