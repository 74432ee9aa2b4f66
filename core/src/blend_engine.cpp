// The CPU blend engine: each piece goes under the running result with core's over.
#include "vl3/blend_engine.hpp"

#include <algorithm>

#include "vl3/error.hpp"

namespace vl3 {

void CpuBlendEngine::blendInOrder(const std::vector<PixelSpan>& pieces, int, Rgba* out, StageTimer& timer) {
  auto scope = timer.measure(stage::blend);
  if (pieces.empty()) return;
  const std::size_t count = pieces.front().count;
  if (out != pieces.front().data) std::copy(pieces.front().data, pieces.front().data + count, out);
  for (std::size_t i = 1; i < pieces.size(); ++i) {
    if (pieces[i].count != count) fail("cpu blend engine", "pieces of different sizes");
    blendUnder(out, pieces[i].data, count);
  }
}

}  // namespace vl3
