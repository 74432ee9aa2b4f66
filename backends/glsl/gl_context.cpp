// The OSMesa and EGL context providers (each compiled when its library is found), and
// the choice between them; a failure lists every provider tried and why.
#include "gl_context.hpp"

#include <vector>

#include "vl3/error.hpp"
#include "vl3/render/backend_support.hpp"
#include "vl3/renderer.hpp"

#ifdef VL3_HAVE_OSMESA
#include <GL/osmesa.h>
#endif
#ifdef VL3_HAVE_EGL
#include <EGL/egl.h>
#include <EGL/eglext.h>
#endif

namespace vl3::glsl {

void failMissing(const std::string& function, const std::string& provider) {
  fail("glsl", provider + " does not provide " + function + " (OpenGL 4.5 core is required)");
}

void GlApi::check(const std::string& what) const {
  const GLenum error = GetError();
  if (error == GL_NO_ERROR) return;
  const std::string name = error == GL_OUT_OF_MEMORY       ? "GL_OUT_OF_MEMORY"
                           : error == GL_INVALID_VALUE     ? "GL_INVALID_VALUE"
                           : error == GL_INVALID_OPERATION ? "GL_INVALID_OPERATION"
                           : error == GL_INVALID_ENUM      ? "GL_INVALID_ENUM"
                                                           : "GL error " + std::to_string(error);
  fail("glsl", what + " failed: " + name);
}

std::string GlContext::description() const {
  auto text = [&](GLenum name) {
    const auto* value = reinterpret_cast<const char*>(gl_.GetString(name));
    return std::string(value ? value : "?");
  };
  return "OpenGL " + text(GL_VERSION) + " on " + text(GL_RENDERER) + ", via " + provider();
}

namespace {

#ifdef VL3_HAVE_OSMESA
// Software rendering with Mesa's llvmpipe; the renderer draws into its own framebuffer
// objects, so the context's own buffer is one pixel.
class OsmesaContext final : public GlContext {
 public:
  OsmesaContext() {
    const int attributes[] = {OSMESA_FORMAT,
                              OSMESA_RGBA,
                              OSMESA_DEPTH_BITS,
                              0,
                              OSMESA_PROFILE,
                              OSMESA_CORE_PROFILE,
                              OSMESA_CONTEXT_MAJOR_VERSION,
                              4,
                              OSMESA_CONTEXT_MINOR_VERSION,
                              5,
                              0};
    context_ = OSMesaCreateContextAttribs(attributes, nullptr);
    if (!context_) fail("osmesa", "OSMesaCreateContextAttribs gave no OpenGL 4.5 core context");
    makeCurrent();
    gl_.load([](const char* name) { return reinterpret_cast<void*>(OSMesaGetProcAddress(name)); }, "osmesa");
  }
  ~OsmesaContext() override { OSMesaDestroyContext(context_); }
  std::string provider() const override { return "osmesa"; }
  void makeCurrent() override {
    if (!OSMesaMakeCurrent(context_, pixel_, GL_UNSIGNED_BYTE, 1, 1)) fail("osmesa", "OSMesaMakeCurrent failed");
  }

 private:
  OSMesaContext context_ = nullptr;
  unsigned char pixel_[4] = {0, 0, 0, 0};
};
#endif

#ifdef VL3_HAVE_EGL
// Headless EGL: the first device that initialises (EGL_EXT_device_enumeration, as on
// GPU nodes), else Mesa's surfaceless platform, else the default display.
class EglContext final : public GlContext {
 public:
  EglContext() {
    std::string problems;
    for (EGLDisplay display : initialisedDisplays()) {
      const std::string problem = createOn(display);
      if (problem.empty()) {
        makeCurrent();
        gl_.load([](const char* name) { return reinterpret_cast<void*>(eglGetProcAddress(name)); }, "egl");
        return;
      }
      problems += (problems.empty() ? "" : ", ") + problem;
    }
    fail("egl", "no EGL display gave an OpenGL 4.5 core context (" +
                    (problems.empty() ? std::string("none initialised") : problems) +
                    "); is a GPU driver with EGL installed?");
  }
  // The display stays initialised: it is shared by every context of the process, and
  // eglTerminate would end them all.
  ~EglContext() override {
    if (eglGetCurrentContext() == context_) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
  }
  std::string provider() const override { return "egl"; }
  void makeCurrent() override {
    if (eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) != EGL_TRUE)
      fail("egl", "eglMakeCurrent without a surface failed (EGL_KHR_surfaceless_context needed)");
  }

 private:
  // The displays that initialise, once per process, in the order to try them.
  static const std::vector<EGLDisplay>& initialisedDisplays() {
    static const std::vector<EGLDisplay> displays = [] {
      std::vector<EGLDisplay> usable;
      for (EGLDisplay display : candidateDisplays())
        if (display != EGL_NO_DISPLAY && eglInitialize(display, nullptr, nullptr) == EGL_TRUE)
          usable.push_back(display);
      return usable;
    }();
    return displays;
  }

  // Every device (EGL_EXT_device_enumeration, as on GPU nodes), Mesa's surfaceless
  // platform, then the default display.
  static std::vector<EGLDisplay> candidateDisplays() {
    auto getPlatformDisplay =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    auto queryDevices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    std::vector<EGLDisplay> candidates;
    if (getPlatformDisplay && queryDevices) {
      EGLDeviceEXT devices[16];
      EGLint found = 0;
      // Ranks on one node start at different devices (one rank per GPU).
      if (queryDevices(16, devices, &found) == EGL_TRUE)
        for (EGLint i = 0; i < found; ++i)
          candidates.push_back(
              getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[(i + localRankOnNode()) % found], nullptr));
    }
    if (getPlatformDisplay)
      candidates.push_back(getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr));
    candidates.push_back(eglGetDisplay(EGL_DEFAULT_DISPLAY));
    return candidates;
  }

  // An OpenGL 4.5 core context on the display, or what went wrong.
  std::string createOn(EGLDisplay display) {
    if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) return "eglBindAPI(EGL_OPENGL_API) failed";
    const EGLint configAttributes[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                       EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    if (eglChooseConfig(display, configAttributes, &config, 1, &count) != EGL_TRUE || count < 1)
      return "no config with OpenGL rendering";
    const EGLint contextAttributes[] = {
        EGL_CONTEXT_MAJOR_VERSION,           4,       EGL_CONTEXT_MINOR_VERSION, 5, EGL_CONTEXT_OPENGL_PROFILE_MASK,
        EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, contextAttributes);
    if (context == EGL_NO_CONTEXT) return "eglCreateContext gave no 4.5 core context";
    display_ = display;
    context_ = context;
    return "";
  }

  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};
#endif

std::unique_ptr<GlContext> makeOne(const std::string& provider) {
#ifdef VL3_HAVE_OSMESA
  if (provider == "osmesa") return std::make_unique<OsmesaContext>();
#endif
#ifdef VL3_HAVE_EGL
  if (provider == "egl") return std::make_unique<EglContext>();
#endif
  fail(provider, std::string("this build has no ") + provider + " provider (compiled: " + compiledProviders() + ")");
}

}  // namespace

const char* compiledProviders() {
#if defined(VL3_HAVE_EGL) && defined(VL3_HAVE_OSMESA)
  return "egl, osmesa";
#elif defined(VL3_HAVE_EGL)
  return "egl";
#elif defined(VL3_HAVE_OSMESA)
  return "osmesa";
#else
  return "none";
#endif
}

std::unique_ptr<GlContext> makeContext(const std::string& provider) {
  if (provider != "auto" && provider != "osmesa" && provider != "egl")
    fail("--gl-context", "expected osmesa, egl or auto, got '" + provider + "'");
  // auto: a GPU through EGL first, then software through OSMesa.
  const std::vector<std::string> order =
      provider == "auto" ? std::vector<std::string>{"egl", "osmesa"} : std::vector<std::string>{provider};
  std::string tried;
  for (const auto& name : order) {
    try {
      return makeOne(name);
    } catch (const Error& e) {
      tried += std::string(tried.empty() ? "" : "; ") + e.what();
    }
  }
  fail("glsl", "no OpenGL 4.5 context: tried " + tried);
}

}  // namespace vl3::glsl
