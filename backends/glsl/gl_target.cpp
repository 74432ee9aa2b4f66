// The float render target: an RGBA32F texture behind a framebuffer object, with
// fixed-function blending set to the premultiplied front-to-back "under".
#include "gl_target.hpp"

#include <algorithm>
#include <cstring>

#include "vl3/error.hpp"

namespace vl3::glsl {

void FloatTarget::release() {
  if (framebuffer_) gl_.DeleteFramebuffers(1, &framebuffer_);
  if (texture_) gl_.DeleteTextures(1, &texture_);
  framebuffer_ = texture_ = 0;
}

void FloatTarget::bindCleared(int width, int height) {
  if (width != width_ || height != height_ || !framebuffer_) {
    release();
    gl_.GenTextures(1, &texture_);
    gl_.BindTexture(GL_TEXTURE_2D, texture_);
    gl_.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, width, height, 0, GL_RGBA, GL_FLOAT, nullptr);
    gl_.check("allocating a " + std::to_string(width) + " x " + std::to_string(height) + " float RGBA target");
    gl_.GenFramebuffers(1, &framebuffer_);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
    gl_.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, texture_, 0);
    if (gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      fail("glsl", "a float RGBA framebuffer is not supported by this context");
    width_ = width;
    height_ = height;
  }
  gl_.BindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  gl_.Viewport(0, 0, width, height);
  gl_.ClearColor(0.0f, 0.0f, 0.0f, 0.0f);
  gl_.Clear(GL_COLOR_BUFFER_BIT);
  // dst = dst + (1 - dst.a) src: src goes under what is there (front to back).
  gl_.Enable(GL_BLEND);
  gl_.BlendEquation(GL_FUNC_ADD);
  gl_.BlendFuncSeparate(GL_ONE_MINUS_DST_ALPHA, GL_ONE, GL_ONE_MINUS_DST_ALPHA, GL_ONE);
}

void FloatTarget::readInto(Image& image) const { readInto(image.pixels().data(), image.width(), image.height()); }

void FloatTarget::readInto(Rgba* pixels, int width, int height) const {
  gl_.BindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  gl_.PixelStorei(GL_PACK_ALIGNMENT, 4);
  gl_.ReadPixels(0, 0, width, height, GL_RGBA, GL_FLOAT, pixels);
  gl_.check("reading the image back");
}

void growTexturePool(const GlApi& gl, std::vector<GLuint>& pool, std::size_t count) {
  while (pool.size() < count) {
    GLuint texture = 0;
    gl.GenTextures(1, &texture);
    pool.push_back(texture);
  }
}

int maxTargetSide(const GlApi& gl) {
  GLint texture = 0, viewport[2] = {0, 0};
  gl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &texture);
  gl.GetIntegerv(GL_MAX_VIEWPORT_DIMS, viewport);
  return std::min({texture, viewport[0], viewport[1]});
}

void uploadStorageBlock(const GlApi& gl, GLuint buffer, const void* data, std::size_t bytes, GLenum usage) {
  std::vector<unsigned char> padded(storageBlockBytes(bytes), 0);
  std::memcpy(padded.data(), data, bytes);
  gl.BindBuffer(GL_SHADER_STORAGE_BUFFER, buffer);
  gl.BufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(padded.size()), padded.data(), usage);
}

}  // namespace vl3::glsl
