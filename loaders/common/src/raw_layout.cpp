// Raw voxels read from files laid out one after another: whole, or a box of them
// read row by row (a rank's block), converted to native byte order.
#include "vl3/loaders/raw_layout.hpp"

#include <fstream>

#include "vl3/error.hpp"
#include "vl3/io.hpp"

namespace vl3 {

Volume readRaw(const RawLayout& layout) {
  const std::int64_t bytes = checkedByteCount(layout.geometry.dims, layout.type, layout.what);
  auto data = readVoxelFiles(layout.files, layout.offset, bytes, layout.what);
  toNativeEndian(*data, layout.type, layout.endian);
  return Volume(layout.geometry, layout.type, std::move(data));
}

Volume readRawRegion(const RawLayout& layout, const Index3& lo, const Index3& hi) {
  const Geometry& g = layout.geometry;
  const std::int64_t bytes = checkedByteCount(g.dims, layout.type, layout.what);
  const auto starts = checkVoxelFiles(layout.files, layout.offset, bytes, layout.what);
  const auto size = static_cast<std::int64_t>(voxelSize(layout.type));
  const std::int64_t perFile = bytes / static_cast<std::int64_t>(layout.files.size());
  const Geometry local = regionGeometry(g, lo, hi);
  auto data = std::make_shared<std::vector<std::byte>>(
      static_cast<std::size_t>(checkedByteCount(local.dims, layout.type, layout.what)));
  std::vector<std::ifstream> streams(layout.files.size());
  const std::int64_t rowBytes = local.dims.x * size;
  auto* out = reinterpret_cast<char*>(data->data());
  for (std::int64_t z = 0; z < local.dims.z; ++z)
    for (std::int64_t y = 0; y < local.dims.y; ++y, out += rowBytes) {
      const std::int64_t global = (((lo.z + z) * g.dims.y + (lo.y + y)) * g.dims.x + lo.x) * size;
      // A row may straddle two files when the files are not whole slices.
      for (std::int64_t done = 0; done < rowBytes;) {
        const auto file = static_cast<std::size_t>((global + done) / perFile);
        const std::int64_t within = (global + done) % perFile;
        const std::int64_t take = std::min(rowBytes - done, perFile - within);
        auto& in = streams[file];
        if (!in.is_open()) in.open(layout.files[file], std::ios::binary);
        in.seekg(starts[file] + within);
        in.read(out + done, take);
        if (in.gcount() != take) fail(layout.files[file], "short read");
        countBytesRead(take);
        done += take;
      }
    }
  toNativeEndian(*data, layout.type, layout.endian);
  return Volume(local, layout.type, std::move(data));
}

Volume RawLayoutLoader::load(const std::string& path, const LoadOptions& options) const {
  return readRaw(layout(path, options));
}

std::optional<VolumeInfo> RawLayoutLoader::probe(const std::string& path, const LoadOptions& options) const {
  const RawLayout raw = layout(path, options);
  checkVoxelFiles(raw.files, raw.offset, checkedByteCount(raw.geometry.dims, raw.type, raw.what), raw.what);
  return VolumeInfo{raw.geometry, raw.type};
}

Volume RawLayoutLoader::loadRegion(const std::string& path, const LoadOptions& options, const Index3& lo,
                                   const Index3& hi) const {
  return readRawRegion(layout(path, options), lo, hi);
}

}  // namespace vl3
