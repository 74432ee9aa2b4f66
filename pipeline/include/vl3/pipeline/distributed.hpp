// The frame loop's per-rank driver: each rank reads and renders its own block,
// a compositor blends the partial images, rank 0 writes the image and the timings.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "vl3/communicator.hpp"
#include "vl3/error.hpp"
#include "vl3/pipeline/pipeline.hpp"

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
// What the model decides once the volume's global lattice is known (model::compositorChooser):
// the compositor (`--compositor auto` consults it) and why, and the link bandwidth that
// `--compress` left unset weighs (0: none calibrated, kDefaultLinkBytesPerSecond). Without a
// chooser, the scene's compositor is resolved by name ("auto": the first registered).
struct CompositingChoice {
  std::string compositor;
  nlohmann::json why;
  double linkBytesPerSecond = 0;
};
using CompositorChooser = std::function<CompositingChoice(const Geometry& global, int ranks)>;

// The frame loop's driver for one rank of comm.size(): this rank reads and renders its own
// block, and every frame is composited into rank 0's image with the chosen compositor.
// Every rank must pass the same scene.
std::unique_ptr<FrameDriver> makeRankDriver(const Registries& registries, const Scene& scene, Communicator& comm,
                                            const CompositorChooser& choose = {});

// Runs a whole scene on every rank; rank 0 writes the images and the timings file.
std::vector<FrameReport> runDistributedScene(const Registries& registries, const Scene& scene, Communicator& comm,
                                             const std::function<void(const std::string&)>& progress,
                                             const CompositorChooser& choose = {});

}  // namespace vl3
