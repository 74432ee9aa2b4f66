// Binary swap's exchange as the model costs it, declared whether or not it is compiled in: a
// fold to the largest power of two, then log2 of it rounds of pairwise halves.
#include <algorithm>
#include <bit>

#include "vl3/compositor.hpp"

namespace vl3 {

void declareBinarySwapExchange(ExchangeShapes& shapes) {
  auto halves = [](int ranks) {
    const auto power = std::bit_floor(static_cast<unsigned>(std::max(ranks, 1)));
    return std::vector<int>(static_cast<std::size_t>(std::countr_zero(power)), 2);
  };
  shapes.push_back({"binary-swap", ExchangeShape::Kind::SwapRounds, true, halves});
}

}  // namespace vl3
