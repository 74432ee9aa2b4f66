// A float RGBA render target (texture + framebuffer object) of one image size, storage-block
// uploads and the embedded shader sources; shared by the ray caster and the blend engine.
#pragma once
#include <cstddef>
#include <vector>

#include "gl_context.hpp"
#include "gl_program.hpp"
#include "vl3/image.hpp"

namespace vl3::glsl {

namespace embedded {
extern const char* const layout_h;
extern const char* const raycast_frag;
extern const char* const fullscreen_vert;
extern const char* const blend_frag;
}  // namespace embedded

class FloatTarget {
 public:
  explicit FloatTarget(const GlApi& gl) : gl_(gl) {}
  ~FloatTarget() { release(); }
  FloatTarget(const FloatTarget&) = delete;
  FloatTarget& operator=(const FloatTarget&) = delete;

  // Binds a width x height RGBA32F target (re-created when the size changes), cleared
  // to transparent, with premultiplied "under" blending on: each draw goes behind.
  void bindCleared(int width, int height);
  // glReadPixels into the image (rows in image order: the shaders write row py at y = py).
  void readInto(Image& image) const;
  void readInto(Rgba* pixels, int width, int height) const;

 private:
  void release();
  const GlApi& gl_;
  GLuint texture_ = 0, framebuffer_ = 0;
  int width_ = 0, height_ = 0;
};

// Adds texture names to `pool` until it holds `count`; kept for reuse across frames.
void growTexturePool(const GlApi& gl, std::vector<GLuint>& pool, std::size_t count);

// Bytes a std430 block of a `bytes`-sized host struct takes in a storage buffer: drivers size
// blocks in 16-byte steps (Mesa gives a 340-byte Vl3Effects 352), and reads from a buffer
// smaller than its block are undefined.
constexpr std::size_t storageBlockBytes(std::size_t bytes) { return (bytes + 15) / 16 * 16; }
// Fills `buffer` with the struct at `data`, zero-padded to storageBlockBytes.
void uploadStorageBlock(const GlApi& gl, GLuint buffer, const void* data, std::size_t bytes, GLenum usage);

// Largest image side the context can render to (texture size and viewport limits).
int maxTargetSide(const GlApi& gl);

}  // namespace vl3::glsl
