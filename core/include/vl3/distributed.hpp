// The sort-last pipeline across ranks: each rank reads and renders its own block,
// a compositor blends the partial images, rank 0 writes the image and the timings.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "vl3/communicator.hpp"
#include "vl3/error.hpp"
#include "vl3/pipeline.hpp"

namespace vl3 {

// An error every rank agreed on at a phase boundary: every rank throws it, rank 0
// reports it, and all exit normally with a failure status (no abort needed).
class AgreedError : public Error {
 public:
  using Error::Error;
};

// Runs `phase` on every rank; if any rank failed, every rank throws AgreedError
// carrying the first failing rank's message ("rank 3: <what>").
void agreeOnPhase(Communicator& comm, const std::function<void()>& phase);

// One rank per block (comm.size() blocks). Returns the frame reports on rank 0
// (other ranks return theirs without records).
std::vector<FrameReport> runDistributedScene(const Registries& registries, const Scene& scene, Communicator& comm,
                                             const std::function<void(const std::string&)>& progress);

}  // namespace vl3
