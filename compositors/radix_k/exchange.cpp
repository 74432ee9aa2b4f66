// Radix-k's exchange as the model costs it, declared whether or not it is compiled in: rounds of
// N's default factors unless --radix-k gives them.
#include "vl3/compositor.hpp"

namespace vl3 {

void declareRadixKExchange(ExchangeShapes& shapes) {
  shapes.push_back({"radix-k", ExchangeShape::Kind::SwapRounds, false, defaultRadixFactors});
}

}  // namespace vl3
