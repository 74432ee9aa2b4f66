// The vl3 subcommands, separated from argument parsing so tests can call them.
// Each returns the process exit code.
#pragma once
#include <functional>
#include <iosfwd>
#include <string>

#include "vl3/communicator.hpp"
#include "vl3/pipeline/scene.hpp"

namespace vl3::app {

int listBackends(std::ostream& out);
// `verbose` adds which kernel variant (effect set) ran on which backend.
int render(const Scene& scene, bool quiet, std::ostream& out, std::ostream& err, bool verbose = false);
// The same across the ranks of `comm`; only rank 0 prints.
// Runs `body` as one rank of an MPI job: an error every rank agreed on is reported once, by rank
// 0, and returns 1; any other failure may leave ranks waiting on this one in the middle of an
// exchange, so `abortAll` ends them all rather than let them hang.
int runAsRank(Communicator& comm, const std::function<int()>& body, const std::function<void(int)>& abortAll);
int renderDistributed(const Scene& scene, Communicator& comm, bool quiet, std::ostream& out, std::ostream& err,
                      bool verbose = false);
int info(const std::string& path, const LoadOptions& options, int bins, std::ostream& out);
// vl3 render --dry-run: the model's per-stage prediction for the scene on `ranks` ranks
// and each rank's memory, without rendering (needs a calibration).
int dryRun(const Scene& scene, int ranks, std::ostream& out);

}  // namespace vl3::app
