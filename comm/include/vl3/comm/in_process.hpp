// Ranks as threads of one process, so every compositor and the per-rank frame loop run
// without mpiexec (tests, calibration).
#pragma once
#include <functional>

#include "vl3/communicator.hpp"

namespace vl3 {

// Runs `body` on `ranks` threads, each with its own in-process communicator, and
// rethrows the first exception any rank raised (after all ranks have finished).
void runInProcess(int ranks, const std::function<void(Communicator&)>& body);

}  // namespace vl3
