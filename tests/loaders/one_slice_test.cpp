// One-slice volumes (a 2D NRRD here) read as slabs one spacing thick, whole and by region, and
// rendered face on by --slice where the slice alone, having no thickness, shows nothing.
#include <gtest/gtest.h>

#include "loader_fixtures.hpp"
#include "vl3/pipeline/scene.hpp"
#include "vl3/render/transfer_function.hpp"

namespace vl3 {
namespace {

using test::load;

const Index3 kSlice(6, 4, 1);

// A 2D NRRD whose values rise along x (40 per column) and 1 per row.
std::string writeSlice() {
  std::string bytes;
  for (int y = 0; y < kSlice.y; ++y)
    for (int x = 0; x < kSlice.x; ++x) bytes += static_cast<char>(40 * x + y);
  const std::string path = test::temporaryPath("slice.nrrd");
  test::writeFile(path, "NRRD0004\ntype: uint8\ndimension: 2\nsizes: 6 4\nspacings: 0.5 2\nencoding: raw\n\n" + bytes);
  return path;
}

double sliceValue(std::int64_t x, std::int64_t y) { return static_cast<double>(40 * x + y); }

TEST(OneSlice, A2dImageIsReadAsASlabOneSpacingThick) {
  const std::string path = writeSlice();
  const Volume v = load(path);
  EXPECT_EQ(v.dims(), Index3(6, 4, 2));
  EXPECT_EQ(v.geometry().spacing, glm::dvec3(0.5, 2, 1));
  EXPECT_EQ(v.geometry().origin, glm::dvec3(0, 0, -0.5));  // the slice at z = 0, half a spacing either side
  for (std::int64_t z = 0; z < 2; ++z)
    for (std::int64_t y = 0; y < kSlice.y; ++y)
      for (std::int64_t x = 0; x < kSlice.x; ++x) ASSERT_EQ(v.value(x, y, z), sliceValue(x, y));
  const auto loader = selectLoader(builtinRegistries(), path, {});
  ASSERT_TRUE(loader->probe(path, {}).has_value());
  EXPECT_EQ(loader->probe(path, {})->geometry.dims, Index3(6, 4, 2));
  EXPECT_TRUE(test::notesMention(loader->describe(path, {}), "one slice along z: rendered as a slab one spacing"));
  // A rank's region of the slab: its upper plane, columns 1..3.
  const Volume region = loader->loadRegion(path, {}, Index3(1, 0, 1), Index3(3, 3, 1));
  EXPECT_EQ(region.dims(), Index3(3, 4, 1));
  EXPECT_EQ(region.geometry().origin, glm::dvec3(0.5, 0, 0.5));
  EXPECT_EQ(region.value(0, 2, 0), sliceValue(1, 2));
  EXPECT_EQ(region.value(2, 3, 0), sliceValue(3, 3));
}

TEST(OneSlice, SliceLooksStraightAtItAndTheSliceAloneShowsNothing) {
  const Volume slab = load(writeSlice());
  CameraSpec spec;
  spec.slice = true;
  spec.projection = Projection::Orthographic;
  const Camera camera = frameCamera(spec, slab.geometry(), 1.0, 0, 1);
  EXPECT_NEAR(glm::normalize(camera.eye - camera.target).z, 1.0, 1e-12);  // down the slab's normal
  EXPECT_NEAR(camera.up.y, 1.0, 1e-12);
  const TransferFunction tf({{0.0, {1, 1, 1}}, {255.0, {1, 1, 1}}}, {{0.0, 0.0}, {255.0, 1.0}}, std::nullopt);
  const Image image = test::renderVolume("reference", slab, camera, tf, 48, 48);
  ASSERT_TRUE(test::showsSomething(image, 200));
  // Face on, opacity rises with x: the right of the footprint is more opaque than its left.
  auto columnAlpha = [&](int x) {
    float alpha = 0;
    for (int y = 0; y < image.height(); ++y) alpha = std::max(alpha, image.at(x, y).a);
    return alpha;
  };
  float left = 0, right = 0;
  for (int x = 0; x < image.width() / 3; ++x) left = std::max(left, columnAlpha(x));
  for (int x = 2 * image.width() / 3; x < image.width(); ++x) right = std::max(right, columnAlpha(x));
  EXPECT_GT(right, left + 0.05f);
  // The slice as it is in the file, with no thickness: nothing to see, which is why it is a slab.
  Geometry flat = slab.geometry();
  flat.dims.z = 1;
  flat.origin.z = 0;
  Volume slice(flat, VoxelType::UInt8);
  for (std::int64_t y = 0; y < kSlice.y; ++y)
    for (std::int64_t x = 0; x < kSlice.x; ++x) slice.setValue(x, y, 0, sliceValue(x, y));
  EXPECT_EQ(test::coveredPixels(test::renderVolume("reference", slice, camera, tf, 48, 48)), 0);
}

// Unset, --slice follows the volume: a slab under the default orbit is seen face on; a camera
// set otherwise, or slice false, keeps the orbit; a volume that is no slab keeps it too.
TEST(OneSlice, ASlabIsSeenFaceOnByDefault) {
  const Geometry slab = load(writeSlice()).geometry();
  auto viewAxis = [](const CameraSpec& spec, const Geometry& g) {
    return glm::normalize(frameCamera(spec, g, 1.0, 0, 1).eye - frameCamera(spec, g, 1.0, 0, 1).target);
  };
  EXPECT_NEAR(viewAxis(CameraSpec{}, slab).z, 1.0, 1e-12);
  CameraSpec turned;
  turned.azimuth = 75;
  EXPECT_LT(viewAxis(turned, slab).z, 0.5);
  CameraSpec off;
  off.slice = false;
  EXPECT_LT(viewAxis(off, slab).z, 0.5);
  Geometry cube = slab;
  cube.dims.z = 3;  // three planes: no slab, and z still its thinnest extent (2 against 2.5 and 6)
  EXPECT_LT(viewAxis(CameraSpec{}, cube).z, 0.5);
  CameraSpec on;
  on.slice = true;
  EXPECT_NEAR(viewAxis(on, cube).z, 1.0, 1e-12);  // asked for: the thinnest axis, here z
}

}  // namespace
}  // namespace vl3
