// The CPU blend engine: each piece goes under the running result with core's over.
#include "vl3/blend_engine.hpp"

namespace vl3 {

std::vector<Rgba> CpuBlendEngine::blendInOrder(const std::vector<std::vector<Rgba>>& pieces, int, StageTimer& timer) {
  auto scope = timer.measure(stage::blend);
  if (pieces.empty()) return {};
  std::vector<Rgba> result = pieces.front();
  for (std::size_t i = 1; i < pieces.size(); ++i) blendUnder(result.data(), pieces[i].data(), result.size());
  return result;
}

}  // namespace vl3
