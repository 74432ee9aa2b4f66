// Every voxel type in both byte orders: raw files written here read back exactly,
// and each type renders on every backend like the reference.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <limits>

#include "test_support.hpp"
#include "vl3/io.hpp"

namespace vl3 {
namespace {

const VoxelType kTypes[] = {VoxelType::UInt8,  VoxelType::Int8,  VoxelType::UInt16,  VoxelType::Int16,
                            VoxelType::UInt32, VoxelType::Int32, VoxelType::Float32, VoxelType::Float64};

// A smooth blob spanning most of the type's range (negative values for signed types).
double blob(VoxelType type, std::int64_t x, std::int64_t y, std::int64_t z, const Index3& n) {
  const double r = std::hypot(x - n.x / 2.0, y - n.y / 2.0, z - n.z / 2.0) / (n.x / 2.0);
  const double u = std::max(0.0, 1.0 - r);  // 0 .. 1
  return dispatchVoxelType(type, [&](auto tag) {
    using T = typename decltype(tag)::type;
    if constexpr (std::is_floating_point_v<T>) return 100.0 * u - 20.0;
    const double lo = std::is_signed_v<T> ? std::numeric_limits<T>::min() / 2.0 : 0.0;
    return std::round(lo + u * (std::numeric_limits<T>::max() * 0.9 - lo));
  });
}

Volume makeBlob(VoxelType type) {
  const Index3 n{19, 17, 15};
  Volume volume(Geometry{n, {1, 1, 1}, {0, 0, 0}}, type);
  for (std::int64_t z = 0; z < n.z; ++z)
    for (std::int64_t y = 0; y < n.y; ++y)
      for (std::int64_t x = 0; x < n.x; ++x) volume.setValue(x, y, z, blob(type, x, y, z, n));
  return volume;
}

class VoxelTypes : public ::testing::TestWithParam<VoxelType> {};

TEST_P(VoxelTypes, RawRoundTripInBothByteOrders) {
  const VoxelType type = GetParam();
  const Volume original = makeBlob(type);
  for (Endian endian : {Endian::Little, Endian::Big}) {
    std::vector<std::byte> bytes(original.bytes(), original.bytes() + original.byteSize());
    toNativeEndian(bytes, type, endian);  // native -> file order (a swap is its own inverse)
    const std::string path = test::temporaryPath(std::string(voxelTypeName(type)) + ".raw");
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    LoadOptions options;
    options.dims = original.dims();
    options.type = type;
    options.endian = endian;
    const Volume loaded = loadVolume(builtinRegistries(), path, options);
    ASSERT_EQ(loaded.byteSize(), original.byteSize());
    EXPECT_EQ(std::memcmp(loaded.bytes(), original.bytes(), original.byteSize()), 0)
        << voxelTypeName(type) << (endian == Endian::Big ? " big" : " little");
  }
}

TEST_P(VoxelTypes, EveryBackendRendersLikeTheReference) {
  const Volume volume = makeBlob(GetParam());
  const ValueRange range = computeRange(volume);
  const TransferFunction tf = TransferFunction::ramp(range.min, range.max, 0.5);
  const Camera camera = orbitCamera(volume.geometry(), 35, 25, 1.0);
  const Image expected = test::renderVolume("reference", volume, camera, tf, 48, 48);
  for (const auto* entry : builtinRegistries().backends.entries()) {
    std::string whyNot;
    if (!entry->available(whyNot) || entry->name == "reference") continue;
    const auto diff = test::compareImages(expected, test::renderVolume(entry->name, volume, camera, tf, 48, 48));
    EXPECT_LE(diff.maxAbs8, 2.0) << entry->name;
    EXPECT_GE(diff.psnr, 50.0) << entry->name;
  }
  EXPECT_TRUE(test::showsSomething(expected, 100, 0.05f));
}

INSTANTIATE_TEST_SUITE_P(AllTypes, VoxelTypes, ::testing::ValuesIn(kTypes),
                         [](const auto& test) { return std::string(voxelTypeName(test.param)); });

}  // namespace
}  // namespace vl3
