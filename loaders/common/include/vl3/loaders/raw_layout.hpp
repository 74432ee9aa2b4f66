// Raw voxels laid out in files as a header or the flags describe them, readable whole or
// by region: what the raw, NRRD and MetaImage loaders share.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "vl3/loader.hpp"
#include "vl3/volume.hpp"

namespace vl3 {

// Uncompressed voxels laid out in files (one after another), readable by region.
struct RawLayout {
  std::vector<std::string> files;
  std::int64_t offset = 0;  // into the first file; -1: the data ends at the end of the file
  VoxelType type = VoxelType::UInt8;
  Endian endian = Endian::Little;
  Geometry geometry;
  std::string what;  // the header or flags that describe it, for error messages
};

// Whole volume / voxels [lo, hi] (inclusive) of a raw layout, sizes checked, native byte order.
Volume readRaw(const RawLayout& layout);
Volume readRawRegion(const RawLayout& layout, const Index3& lo, const Index3& hi);

// A loader whose header, name or flags lay out uncompressed voxels: read whole, probed (sizes
// checked) and read by region alike; a format supplies the layout only.
class RawLayoutLoader : public Loader {
 public:
  Volume load(const std::string& path, const LoadOptions& options) const override;
  std::optional<VolumeInfo> probe(const std::string& path, const LoadOptions& options) const override;
  Volume loadRegion(const std::string& path, const LoadOptions& options, const Index3& lo,
                    const Index3& hi) const override;

 protected:
  virtual RawLayout layout(const std::string& path, const LoadOptions& options) const = 0;
};

}  // namespace vl3
