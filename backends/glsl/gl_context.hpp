// GL context providers, separate from the renderer: OSMesa (software, headless) and
// EGL (GPU nodes, no display). One renderer serves both through this interface.
#pragma once
#include <memory>
#include <string>

#include "gl_api.hpp"

namespace vl3::glsl {

class GlContext {
 public:
  virtual ~GlContext() = default;
  virtual std::string provider() const = 0;  // "osmesa", "egl"
  // Makes the context current on the calling thread.
  virtual void makeCurrent() = 0;
  const GlApi& gl() const { return gl_; }
  // "OpenGL 4.5 (Core Profile) Mesa 22.3.6 on llvmpipe (...), via osmesa"
  std::string description() const;

 protected:
  GlApi gl_;
};

// The providers compiled into this build, in the order "auto" tries them.
const char* compiledProviders();

// An OpenGL 4.5 core context from `provider` (osmesa, egl or auto). Throws vl3::Error
// listing every provider tried and why each failed.
std::unique_ptr<GlContext> makeContext(const std::string& provider);

}  // namespace vl3::glsl
