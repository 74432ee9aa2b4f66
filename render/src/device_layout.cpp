// The sparse levels as the device kernels read them (device/layout.h).
#include "vl3/error.hpp"
#include "vl3/render/device/layout.hpp"

namespace vl3::device {

Vl3Levels deviceLevels(const SparseField& field, const std::string& backend) {
  if (field.levels().size() > VL3_MAX_LEVELS)
    fail(backend, "the field has " + std::to_string(field.levels().size()) + " levels; the kernels take at most " +
                      std::to_string(VL3_MAX_LEVELS));
  Vl3Levels levels{};
  levels.count = static_cast<int>(field.levels().size());
  for (std::size_t l = 0; l < field.levels().size(); ++l) {
    const SparseLevel& level = field.levels()[l];
    for (int a = 0; a < 3; ++a) {
      levels.dims[l][a] = static_cast<int>(level.dims[a]);
      levels.pages[l][a] = static_cast<int>(level.pages[a]);
      levels.scale[l][a] = static_cast<float>(level.scale[a]);
      levels.offset[l][a] = static_cast<float>(level.offset[a]);
    }
    levels.firstPage[l] = static_cast<int>(level.firstPage);
  }
  return levels;
}

}  // namespace vl3::device
