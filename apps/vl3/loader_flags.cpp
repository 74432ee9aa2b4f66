// The loader flags of `vl3 render` and `vl3 info`.
#include "loader_flags.hpp"

#include "vl3/error.hpp"
#include "vl3/parse.hpp"

namespace vl3::app {

void LoaderFlags::add(CLI::App& command) {
  command.add_option("--dims", dims, "raw data dimensions X,Y,Z");
  command.add_option("--type", type, "raw voxel type: " + vl3::voxelTypeNames());
  command.add_option("--endian", endian, "raw byte order: little or big");
  command.add_option("--spacing", spacing, "voxel spacing SX,SY,SZ (overrides the header)");
  command.add_option("--origin", origin, "world origin OX,OY,OZ (overrides the header)");
  command.add_option("--header-bytes", headerBytes, "bytes to skip at the start of a raw file");
  command.add_option("--loader", loader, "force a loader by name (see --list-backends)");
  command.add_option("--array,--grid", array,
                     "which array (VTK), grid (OpenVDB), field (AMReX) or DICOM series to read (default: the first "
                     "scalar)");
  command.add_option("--component", component,
                     "for multi-component arrays: an index, x/y/z/w, or magnitude (the default)");
}

void LoaderFlags::apply(LoadOptions& options) const {
  if (!dims.empty()) options.dims = vl3::parseDims(dims, "--dims");
  if (!type.empty()) {
    options.type = vl3::parseVoxelType(type);
    if (!options.type)
      vl3::fail("--type", "unknown voxel type '" + type + "' (expected " + vl3::voxelTypeNames() + ")");
  }
  if (!endian.empty()) {
    options.endian = vl3::parseEndian(endian);
    if (!options.endian) vl3::fail("--endian", "expected little or big, got '" + endian + "'");
  }
  if (!spacing.empty()) options.spacing = vl3::parseVec3(spacing, "--spacing");
  if (!origin.empty()) options.origin = vl3::parseVec3(origin, "--origin");
  if (headerBytes >= 0) options.headerBytes = headerBytes;
  if (!loader.empty()) options.loader = loader;
  if (!array.empty()) options.array = array;
  if (!component.empty()) options.component = component;
}

}  // namespace vl3::app
