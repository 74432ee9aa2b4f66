// GL blend engine: every piece becomes an RGBA32F texture; a full-screen draw per piece,
// front first, puts it under the target with (ONE_MINUS_DST_ALPHA, ONE) blending.
#include "gl_blend_engine.hpp"

#include "vl3/error.hpp"
#include "vl3/registry.hpp"

namespace vl3::glsl {

GlBlendEngine::GlBlendEngine(const BackendOptions& options)
    : context_(makeContext(options.get("gl_context", "auto"))), gl_(context_->gl()), programs_(gl_), target_(gl_) {
  gl_.GenVertexArrays(1, &vertexArray_);
}

GlBlendEngine::~GlBlendEngine() {
  try {
    context_->makeCurrent();
  } catch (const Error&) {
    return;
  }
  if (!layers_.empty()) gl_.DeleteTextures(static_cast<GLsizei>(layers_.size()), layers_.data());
  gl_.DeleteVertexArrays(1, &vertexArray_);
}

void GlBlendEngine::blendInOrder(const std::vector<PixelSpan>& pieces, int width, Rgba* out, StageTimer& timer) {
  if (pieces.empty()) return;
  context_->makeCurrent();
  const auto count = pieces.front().count;
  const int height = width > 0 ? static_cast<int>(count / static_cast<std::size_t>(width)) : 0;
  if (height == 0) return;
  if (width > maxTargetSide(gl_) || height > maxTargetSide(gl_))
    fail("gl blend engine", "a " + std::to_string(width) + " x " + std::to_string(height) +
                                " region exceeds the largest render target of " + context_->description());
  {
    auto scope = timer.measure(stage::compositeUpload);
    growTexturePool(gl_, layers_, pieces.size());
    gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 4);
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      if (pieces[i].count != count) fail("gl blend engine", "pieces of different sizes");
      gl_.BindTexture(GL_TEXTURE_2D, layers_[i]);
      gl_.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, width, height, 0, GL_RGBA, GL_FLOAT, pieces[i].data);
      gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
      gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    }
    gl_.Finish();
    gl_.check("uploading " + std::to_string(pieces.size()) + " partial images");
  }
  {
    auto scope = timer.measure(stage::blend);
    bool built = false;
    const GLuint program = programs_.program({{"fullscreen.vert", embedded::fullscreen_vert}},
                                             {{"blend.frag", embedded::blend_frag}}, "", built);
    target_.bindCleared(width, height);
    gl_.UseProgram(program);
    gl_.BindVertexArray(vertexArray_);
    gl_.ActiveTexture(GL_TEXTURE0);
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      gl_.BindTexture(GL_TEXTURE_2D, layers_[i]);
      gl_.DrawArrays(GL_TRIANGLES, 0, 3);
    }
    gl_.Finish();
    gl_.check("blending partial images");
  }
  auto scope = timer.measure(stage::compositeReadback);
  target_.readInto(out, width, height);
}

}  // namespace vl3::glsl

namespace vl3 {

void registerGlBlendEngine(BlenderRegistry& registry) {
  registry.addType<glsl::GlBlendEngine>("gl", 5, "OpenGL blending of the partial images (as the paper's vl3)");
}

}  // namespace vl3
