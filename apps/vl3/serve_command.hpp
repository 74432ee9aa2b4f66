// `vl3 serve`: the render flags and the server's own (--listen, --token, --target-fps, ...), then
// the interactive server over the frame loop, in one process or as one rank of an MPI job.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "scene_flags.hpp"
#include "vl3/communicator.hpp"

namespace vl3::app {

class ServeCommand {
 public:
  void add(CLI::App& app);
  bool chosen() const { return command_ && *command_; }
  int run(Communicator* ranks, const std::function<void(int)>& abortAll);

 private:
  CLI::App* command_ = nullptr;
  std::string sceneFile;
  std::string listen = "127.0.0.1:8080";
  std::string token;
  double targetFps = 15.0;
  int maxClients = 8;
  std::string maxSize = "4096x4096";
  std::string still = "both";
  std::string wall, tile, bezel;
  double wallTimeout = 2.0;
  SceneFlags sceneFlags;
};

}  // namespace vl3::app
