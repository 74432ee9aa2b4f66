// The vl3 command: the MPI session, one CLI11 parser that every rank agrees on, and dispatch to
// the command parsed (render, serve, info, model, bench). Any vl3::Error becomes one line and status 1.
#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>
#include <new>
#include <optional>

#include "bench_cli.hpp"
#include "commands.hpp"
#include "info_command.hpp"
#include "model_cli.hpp"
#include "render_command.hpp"
#include "serve_command.hpp"
#include "vl3/error.hpp"
#include "vl3/pipeline/distributed.hpp"
#include "vl3/registry.hpp"
#ifdef VL3_WITH_MPI
#include "vl3/comm/mpi_communicator.hpp"
#endif

int main(int argc, char** argv) {
#ifdef VL3_WITH_MPI
  // Under mpiexec every rank renders one block; started plainly, vl3 is one rank without MPI.
  std::unique_ptr<vl3::MpiSession> mpi;
  if (vl3::MpiSession::launchedByMpi()) mpi = std::make_unique<vl3::MpiSession>(argc, argv);
#endif
  CLI::App app{"vl3: parallel volume renderer with a performance model"};
  app.require_subcommand(0, 1);
  bool listBackends = false;
  app.add_flag("--list-backends", listBackends, "list every backend and loader, and whether it is available");
  app.set_version_flag("--version", "vl3 0.1.0");

  vl3::app::RenderCommand render;
  render.add(app);

  vl3::app::ServeCommand serve;
  serve.add(app);

  vl3::app::InfoCommand info;
  info.add(app);

  vl3::app::ModelCli modelCli;
  modelCli.add(app);
  vl3::app::BenchCli benchCli;
  benchCli.add(app);

  // Under mpiexec every rank parses the same flags (or, launched MPMD, its own): the ranks
  // agree on the outcome, so a bad flag is reported once, by rank 0, naming the ranks.
  vl3::Communicator* ranksComm = nullptr;  // the ranks' communicator under mpiexec, for every subcommand
#ifdef VL3_WITH_MPI
  std::unique_ptr<vl3::MpiCommunicator> mpiComm;
  if (mpi) ranksComm = (mpiComm = std::make_unique<vl3::MpiCommunicator>()).get();
#endif
  const bool isRankZero = !ranksComm || ranksComm->rank() == 0;
  // Ends every rank at once (a rank failed in the middle of an exchange); one process just exits.
  const auto abortAll = [](int code) {
#ifdef VL3_WITH_MPI
    if (vl3::MpiSession::launchedByMpi()) vl3::MpiSession::abortAll(code);
#endif
    std::exit(code);
  };
  std::optional<int> parsedExit;  // help or version: printed (by rank 0), then exit
  const auto parse = [&] {
    try {
      app.parse(argc, argv);
    } catch (const CLI::Success& e) {
      parsedExit = isRankZero ? app.exit(e) : e.get_exit_code();
    }
  };
  try {
    if (ranksComm)
      vl3::agreeOnPhase(*ranksComm, parse);
    else
      parse();
  } catch (const std::exception& e) {  // CLI::ParseError, or AgreedError carrying one
    if (isRankZero)
      std::cerr << "vl3: error: " << e.what() << "\n(run 'vl3 --help' or 'vl3 render --help' for the flags)\n";
    return 2;
  }
  if (parsedExit) return *parsedExit;

  try {
    // Under mpiexec these print what every rank would print alike: rank 0 alone does.
    if (listBackends) return isRankZero ? vl3::app::listBackends(std::cout) : 0;
    if (const auto code = benchCli.run(ranksComm, std::cout, std::cerr)) return *code;
    if (const auto code = modelCli.run(ranksComm, std::cout, std::cerr)) return *code;
    if (info.chosen()) return isRankZero ? info.run() : 0;
    if (render.chosen()) return render.run(ranksComm, abortAll);
    if (serve.chosen()) return serve.run(ranksComm, abortAll);
    std::cout << app.help();
    return 0;
  } catch (const vl3::AgreedError& e) {
    if (isRankZero) std::cerr << "vl3: error: " << e.what() << "\n";
  } catch (const vl3::Error& e) {
    std::cerr << "vl3: error: " << e.what() << "\n";
  } catch (const std::bad_alloc&) {
    std::cerr << "vl3: error: out of memory (the volume or image is too large for this machine)\n";
  } catch (const std::exception& e) {
    std::cerr << "vl3: error: " << e.what() << "\n";
  }
  return 1;
}
