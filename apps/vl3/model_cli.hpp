// Flags of `vl3 model ...`, kept apart from the other commands' flags.
// add() declares the subcommands; run() dispatches to the one that was parsed.
#pragma once
#include <CLI/CLI.hpp>
#include <iosfwd>
#include <optional>

#include "model_commands.hpp"

namespace vl3::app {

class ModelCli {
 public:
  void add(CLI::App& app);
  // The exit code when a model subcommand was parsed; nothing otherwise.
  // `comm` is the MPI communicator when launched under mpiexec (ping-pong needs it).
  std::optional<int> run(Communicator* comm, std::ostream& out, std::ostream& err);

 private:
  CLI::App *model_ = nullptr, *predict_ = nullptr, *calibrate_ = nullptr, *validate_ = nullptr, *pingPong_ = nullptr;
  PredictOptions predict;
  std::string volume, image, ranks, compositors;
  std::string encodeOn = "ranks";
  CalibrateOptions calibrate;
  std::string calibrateBackends;
  ValidateOptions validate;
  std::string validateRanks, validateCompositors;
  std::string pingPongOut;
  bool pingPongQuick = false;
};

}  // namespace vl3::app
