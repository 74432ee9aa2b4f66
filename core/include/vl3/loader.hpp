// The Loader interface (DESIGN section 3) and the options that describe raw data
// when no header does; loadVolume() picks the loader by scheme, extension or magic.
#pragma once
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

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
  virtual Volume load(const std::string& path, const LoadOptions& options) const = 0;
};

struct Registries;
// Chooses a loader (forced name, scheme, extension, magic bytes, then raw when dims
// are given) and loads; throws vl3::Error naming the file when none fits.
Volume loadVolume(const Registries& registries, const std::string& path, const LoadOptions& options);

}  // namespace vl3
