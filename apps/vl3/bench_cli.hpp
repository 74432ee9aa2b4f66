// Flags of `vl3 bench backends|effects|accuracy`: the benchmarks users run on their own scenes.
// add() declares the subcommands; run() dispatches to the one that was parsed.
#pragma once
#include <CLI/CLI.hpp>
#include <iosfwd>
#include <optional>

#include "model_commands.hpp"

namespace vl3::app {

class BenchCli {
 public:
  void add(CLI::App& app);
  // The exit code when a bench subcommand was parsed; nothing otherwise. `comm`: the ranks'
  // communicator under mpiexec (bench backends then runs every compositor).
  std::optional<int> run(Communicator* comm, std::ostream& out, std::ostream& err);

 private:
  CLI::App *bench_ = nullptr, *benchBackends_ = nullptr, *benchEffects_ = nullptr, *benchAccuracy_ = nullptr;
  BenchQualityOptions quality;
  std::string qualityScene, qualityInput, qualitySize, qualityBackends;
  BenchBackendsOptions bench;
  std::string benchScene, benchInput, benchSize, benchBackendList;
};

}  // namespace vl3::app
