// The glsl backend's own setting, declared whether or not it is compiled in: the GL context
// provider its renderer and its blend engine take.
#include "vl3/component_settings.hpp"

namespace vl3 {

void declareGlslSettings(SettingSpecs& settings) {
  settings.push_back(
      {"glsl", "gl_context", "--gl-context", "GL context provider for the glsl backend: osmesa, egl or auto"});
}

}  // namespace vl3
