// Images: the one "over", blending order, 8-bit conversion and PNG round trips,
// and the limits on image size.
#include "vl3/image.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "test_support.hpp"
#include "vl3/error.hpp"

namespace vl3 {
namespace {

TEST(Image, OverIsAssociativeForPremultipliedColour) {
  const Rgba a(0.2f, 0.1f, 0.0f, 0.3f), b(0.0f, 0.3f, 0.1f, 0.5f), c(0.4f, 0.4f, 0.4f, 0.8f);
  const Rgba left = over(over(a, b), c), right = over(a, over(b, c));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(left[i], right[i], 1e-7);
  EXPECT_FLOAT_EQ(over(a, b).a, 0.3f + 0.7f * 0.5f);
}

TEST(Image, SizeLimits) {
  EXPECT_THROW(Image(0, 10), Error);
  EXPECT_THROW(Image(10, kMaxImageSide + 1), Error);
  EXPECT_NO_THROW(Image(1, 1));
}

TEST(Image, PngRoundTripCompositesOverBackground) {
  Image image(3, 2);
  image.at(0, 0) = Rgba(1.0f, 0.0f, 0.0f, 1.0f);
  image.at(1, 0) = Rgba(0.0f, 0.25f, 0.0f, 0.5f);  // premultiplied half-transparent green
  const std::string path = test::temporaryPath("roundtrip.png");
  writePng(image, path, glm::vec3(0.0f, 0.0f, 1.0f));
  int w = 0, h = 0;
  const auto bytes = readPngRgba8(path, w, h);
  ASSERT_EQ(w, 3);
  ASSERT_EQ(h, 2);
  EXPECT_EQ(bytes[0], 255);
  EXPECT_EQ(bytes[4 + 1], 64);   // 0.25 green
  EXPECT_EQ(bytes[4 + 2], 128);  // half the blue background shows through
  EXPECT_EQ(bytes[8 + 2], 255);  // empty pixel: background
}

TEST(Image, FailedWriteLeavesNoFile) {
  Image image(2, 2);
  const std::string blocker = test::temporaryPath("not-a-folder");
  {
    std::FILE* f = std::fopen(blocker.c_str(), "w");
    std::fclose(f);
  }
  EXPECT_THROW(writePng(image, blocker + "/x.png", glm::vec3(0.0f)), Error);
  EXPECT_FALSE(std::filesystem::exists(blocker + "/x.png"));
}

}  // namespace
}  // namespace vl3
