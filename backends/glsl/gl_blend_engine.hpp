// The GL blend engine (as vl3 blends on the GPU): N partial images up as textures,
// blended under one another in order by fixed-function blending, the result read back.
#pragma once
#include <memory>

#include "gl_context.hpp"
#include "gl_program.hpp"
#include "gl_target.hpp"
#include "vl3/blend_engine.hpp"
#include "vl3/renderer.hpp"

namespace vl3::glsl {

class GlBlendEngine final : public BlendEngine {
 public:
  explicit GlBlendEngine(const BackendOptions& options);
  ~GlBlendEngine() override;
  std::string name() const override { return "gl"; }
  std::string deviceName() const { return context_->description(); }
  // Stages composite-upload (textures, glFinish), blend (one draw per piece, glFinish)
  // and composite-readback (glReadPixels): the terms of paper equations 9-11.
  void blendInOrder(const std::vector<PixelSpan>& pieces, int width, Rgba* out, StageTimer& timer) override;

 private:
  std::unique_ptr<GlContext> context_;
  const GlApi& gl_;
  ProgramCache programs_;
  FloatTarget target_;
  GLuint vertexArray_ = 0;
  std::vector<GLuint> layers_;
};

}  // namespace vl3::glsl
