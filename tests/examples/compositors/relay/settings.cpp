// The relay compositor's own setting, declared whether or not it is compiled in: the rows of
// each band it passes along the chain (--relay-rows, scene key relay_rows).
#include "vl3/component_settings.hpp"

namespace vl3 {

void declareRelaySettings(SettingSpecs& settings) {
  settings.push_back({"relay", "relay_rows", "--relay-rows",
                      "under mpiexec with --compositor relay: rows per band passed along the chain (0: the whole "
                      "image at once)"});
}

}  // namespace vl3
