// Reading one .vti file as the vti loader does, for loaders whose pieces are .vti files
// (the vthb loader's AMR blocks).
#pragma once
#include <string>

#include "vl3/loader.hpp"

namespace vl3::vti {

// The chosen array of a single-piece ImageData file, placed in world space (cell data at
// cell centres).
Volume loadFile(const std::string& path, const LoadOptions& options);
FileDescription describeFile(const std::string& path, const LoadOptions& options);

}  // namespace vl3::vti
