// Parallel direct-send's exchange as the model costs it, declared whether or not it is compiled in.
#include "vl3/compositor.hpp"

namespace vl3 {

void declareParallelDirectSendExchange(ExchangeShapes& shapes) {
  shapes.push_back({"parallel-direct-send", ExchangeShape::Kind::DirectSend, false, {}});
}

}  // namespace vl3
