// `vl3 info`: what a file holds (loader, arrays, dims, type, placement, range, histogram).
#pragma once
#include <CLI/CLI.hpp>
#include <string>

#include "scene_flags.hpp"

namespace vl3::app {

class InfoCommand {
 public:
  void add(CLI::App& app);
  bool chosen() const { return command_ && *command_; }
  int run();

 private:
  CLI::App* command_ = nullptr;
  std::string path;
  int bins = 16;
  SceneFlags loaderFlags;  // the scene settings of the loader group
};

}  // namespace vl3::app
