// The Loader interface (docs/architecture.md) and the options that describe raw data
// when no header does; loadVolume() picks the loader by scheme, extension or magic.
#pragma once
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "vl3/timing.hpp"
#include "vl3/volume.hpp"

namespace vl3 {

struct LoadOptions {
  std::optional<Index3> dims;
  std::optional<VoxelType> type;
  std::optional<Endian> endian;
  std::optional<glm::dvec3> spacing;
  std::optional<glm::dvec3> origin;
  std::int64_t headerBytes = 0;  // bytes to skip at the start of a raw file
  std::string loader;            // force a loader by name ("" = choose)
  std::string array;             // which array (or grid, or series) in the file; "" = the first scalar one
  std::string component;         // see parseComponentChoice
};

// What `vl3 info` shows beyond the voxels: the arrays a file holds, which one was read, and
// how the loader interpreted the file (cell data at cell centres, rescaling, ...).
// An array found in a file, as `vl3 info` lists it.
struct ArrayInfo {
  std::string name;
  std::string association;  // "point", "cell" or "" when the format has no such notion
  std::string type;
  int components = 1;
  std::vector<std::string> details;  // lines printed under it (an OpenVDB grid's boxes, counts)
};

struct FileDescription {
  std::vector<ArrayInfo> arrays;
  std::string chosen;
  int chosenIndex = -1;  // where names repeat (OpenVDB grids): the one read; -1: by `chosen`
  std::vector<std::string> notes;
  std::optional<std::int64_t> activeVoxels;  // sparse formats that define them (OpenVDB)
};

// What a header says before any voxel is read.
struct VolumeInfo {
  Geometry geometry;
  VoxelType type = VoxelType::UInt8;
};

class Loader {
 public:
  virtual ~Loader() = default;
  virtual std::string name() const = 0;
  // Lower-case extensions with the dot, e.g. ".nhdr".
  virtual std::vector<std::string> extensions() const { return {}; }
  // Prefixes such as "synthetic:" that name a source rather than a file.
  virtual std::vector<std::string> schemes() const { return {}; }
  // True when the first bytes of a file look like this format.
  virtual bool sniff(std::span<const std::byte> head) const {
    (void)head;
    return false;
  }
  // True when this loader reads any folder given to it (a DICOM series of slices).
  virtual bool readsDirectories() const { return false; }
  // True when a folder's contents identify this format (an AMReX plotfile's Header); asked
  // before falling back to a loader that reads any folder.
  virtual bool sniffDirectory(const std::string& path) const {
    (void)path;
    return false;
  }
  virtual Volume load(const std::string& path, const LoadOptions& options) const = 0;
  virtual FileDescription describe(const std::string& path, const LoadOptions& options) const {
    (void)path;
    (void)options;
    return {};
  }
  // Loaders that can read a region say what the data is without reading it; others
  // return nothing, and distributed runs read on one rank and scatter.
  virtual std::optional<VolumeInfo> probe(const std::string& path, const LoadOptions& options) const {
    (void)path;
    (void)options;
    return std::nullopt;
  }
  // Voxels [lo, hi] (inclusive), placed in world space; only when probe() answers.
  virtual Volume loadRegion(const std::string& path, const LoadOptions& options, const Index3& lo,
                            const Index3& hi) const;
};

struct Registries;
// Chooses a loader: a forced name, scheme, extension, magic bytes, then raw when dims
// are given; throws vl3::Error naming the file when none fits.
std::unique_ptr<Loader> selectLoader(const Registries& registries, const std::string& path, const LoadOptions& options);
Volume loadVolume(const Registries& registries, const std::string& path, const LoadOptions& options);
// Runs `read` as the load stage and records its read throughput: counters load_bytes and
// load_mb_per_s (bytes read from files, not the volume's size, so compression shows).
void measureLoad(StageTimer& timer, const std::function<void()>& read);

}  // namespace vl3
