// Reference renderer: the simplest correct ray caster, in double precision. Its
// double-precision image is public so analytic tests can check it to 1e-9.
#pragma once
#include <functional>
#include <vector>

#include "vl3/registry.hpp"
#include "vl3/render/effects.hpp"

namespace vl3 {

class ReferenceRenderer final : public Renderer {
 public:
  std::string name() const override { return "reference"; }
  Capabilities capabilities() const override { return {.effects = true, .serial = true}; }
  void setVolume(const Block& block, StageTimer& timer) override;
  void render(const Camera& camera, const RenderParams& params, Image& image, StageTimer& timer) override;
  // The same render before rounding to float: premultiplied RGBA per pixel, row-major.
  std::vector<glm::dvec4> renderDouble(const Camera& camera, const RenderParams& params, int width, int height,
                                       StageTimer& timer) const;

 private:
  // Integrates every owned sample with field(global index position), except those
  // skipPage(position, first sample of its ray) says lie where the transfer function is
  // exactly transparent.
  template <class ValueAt, class SkipPage>
  std::vector<glm::dvec4> march(const Camera& camera, const RenderParams& params, int width, int height,
                                StageTimer& timer, const ValueAt& field, const SkipPage& skipPage) const;
  // One ray with the scene's effects (a pixel's premultiplied RGBA), samples counted in `taken`.
  // Pages skipPage names are left out as in march() (only where that changes nothing).
  template <class ValueAt, class SkipPage>
  glm::dvec4 traceEffects(const LatticeRay& ray, const glm::dvec3& toEye, const SampleSpan& span,
                          const ValueAt& valueAt, const struct EffectsContext& context, std::int64_t& taken,
                          const SkipPage& skipPage) const;
  std::vector<glm::dvec4> renderSparse(const Camera& camera, const RenderParams& params, int width, int height,
                                       StageTimer& timer) const;

  // The block's value at a lattice point (global index position): its voxel, or a sparse field's point.
  double latticeValue(const glm::dvec3& p) const;

  Block block_;
  mutable GradientVolumes gradients_;     // built by the first precomputed frame (renderDouble is const)
  std::vector<float> pageMin_, pageMax_;  // sparse volumes: the field's page ranges
  Index3 pageGrid_{0};
  std::vector<std::uint8_t> tilePages_;  // SparseField::tilePages
};

void registerReferenceBackend(BackendRegistry& registry);

}  // namespace vl3
