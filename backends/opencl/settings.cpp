// The opencl backend's own settings, declared whether or not it is compiled in: the platform
// and device it runs on.
#include "vl3/component_settings.hpp"

namespace vl3 {

void declareOpenclSettings(SettingSpecs& settings) {
  settings.push_back(
      {"opencl", "cl_platform", "--cl-platform", "OpenCL platform: index or name substring (default: automatic)"});
  settings.push_back(
      {"opencl", "cl_device", "--cl-device", "OpenCL device: index or name substring (default: automatic)"});
}

}  // namespace vl3
