// The compositing suites' scene: one volume split for 1..8 ranks, each block's partial image
// rendered on its own, and a compositor run over in-process ranks.
#pragma once
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "test_support.hpp"

namespace vl3::test {

inline constexpr int kCompositingSide = 48;  // image width and height

const Volume& compositingVolume();
const TransferFunction& compositingTf();
// The standard cameras but the grazing one: orbit, orbit_back, along x, along -z, inside.
std::vector<NamedCamera> compositingCameras();
// The whole volume on one block, by the backend the partial images are rendered with.
Image singleRankRender(const Camera& camera);

// Each block's partial image, rendered on its own, and the visibility order.
struct Partials {
  std::vector<Image> images;
  std::vector<int> order;
};
Partials renderPartials(int ranks, const Camera& camera);

struct Outcome {
  Image image;
  double bytesSent = 0;
  std::vector<double> bytesSentByRank;
  std::vector<double> bytesReceivedByRank;
  double messagesSent = 0;
  std::map<std::string, double, std::less<>> rootCounters;  // rank 0's timer's counters
  std::map<std::string, double, std::less<>> counters;      // every rank's, summed
};
// Compositor `name`, made with `settings` (its own, as --flags give them), over
// partials.images.size() in-process ranks; rank 0's image.
Outcome compositeInProcess(const std::string& name, const Partials& partials, const CompositeOptions& options = {},
                           const ComponentSettings& settings = {});

// The same, each rank's partial first copied into memory the ranks share and composited in
// place (CompositeOptions::inPlace), as ranks of one node composite.
Outcome compositeInPlace(const std::string& name, const Partials& partials, const CompositeOptions& options = {});

// Compositor `name`'s compositeShare over in-process ranks: every rank's share, by rank; with
// `inPlace`, from partials in memory the ranks share.
std::vector<ImageShare> sharesInProcess(const std::string& name, const Partials& partials, bool inPlace = false);

// The compositors compiled into this build, by name.
std::vector<std::string> compiledCompositors();

}  // namespace vl3::test
