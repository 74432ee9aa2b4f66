// Serial direct-send's exchange as the model costs it, declared whether or not it is compiled in.
#include "vl3/compositor.hpp"

namespace vl3 {

void declareSerialDirectSendExchange(ExchangeShapes& shapes) {
  shapes.push_back({"serial-direct-send", ExchangeShape::Kind::Gather, false, {}});
}

}  // namespace vl3
