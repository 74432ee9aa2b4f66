// `vl3 render`: its flags, the scene they assemble over a scene file, and the run (in one
// process, or as one rank of an MPI job).
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "scene_flags.hpp"
#include "vl3/communicator.hpp"

namespace vl3::app {

class RenderCommand {
 public:
  void add(CLI::App& app);
  bool chosen() const { return command_ && *command_; }
  // Assembles the scene (agreed on by `ranks` under mpiexec, else nullptr) and renders it.
  // `abortAll` ends every rank at once when one fails in the middle of an exchange.
  int run(Communicator* ranks, const std::function<void(int)>& abortAll);

 private:
  CLI::App* command_ = nullptr;
  std::string sceneFile;
  bool dryRun = false, quiet = false, verbose = false;
  SceneFlags sceneFlags;
};

}  // namespace vl3::app
