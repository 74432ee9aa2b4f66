// The flags that describe how to read a volume (raw dims and type, spacing, the array to read),
// shared by `vl3 render` and `vl3 info`.
#pragma once
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "vl3/loader.hpp"

namespace vl3::app {

struct LoaderFlags {
  std::string dims, type, endian, spacing, origin, loader, array, component;
  std::int64_t headerBytes = -1;

  void add(CLI::App& command);
  // Into `options`, each flag given; a bad value throws vl3::Error naming the flag.
  void apply(LoadOptions& options) const;
};

}  // namespace vl3::app
