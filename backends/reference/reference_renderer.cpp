// Reference renderer: every sample is evaluated exactly in double precision;
// nothing is skipped or approximated.
#include "reference_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "vl3/render/sampling.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {
namespace {
template <class T>
double trilinear(const Volume& data, const Index3& dataLo, const glm::dvec3& p) {
  const Index3& n = data.dims();
  const T* voxels = data.voxels<T>();
  std::int64_t i[3];
  double f[3];
  std::int64_t next[3];
  for (int a = 0; a < 3; ++a) {
    const double local = p[a] - static_cast<double>(dataLo[a]);
    const std::int64_t last = std::max<std::int64_t>(n[a] - 2, 0);
    i[a] = std::clamp(static_cast<std::int64_t>(std::floor(local)), std::int64_t{0}, last);
    f[a] = n[a] > 1 ? local - static_cast<double>(i[a]) : 0.0;
    next[a] = n[a] > 1 ? 1 : 0;
  }
  auto at = [&](int dx, int dy, int dz) {
    return static_cast<double>(voxels[data.linearIndex(i[0] + dx * next[0], i[1] + dy * next[1], i[2] + dz * next[2])]);
  };
  auto lerp = [](double a, double b, double t) { return a + t * (b - a); };
  const double c00 = lerp(at(0, 0, 0), at(1, 0, 0), f[0]);
  const double c10 = lerp(at(0, 1, 0), at(1, 1, 0), f[0]);
  const double c01 = lerp(at(0, 0, 1), at(1, 0, 1), f[0]);
  const double c11 = lerp(at(0, 1, 1), at(1, 1, 1), f[0]);
  return lerp(lerp(c00, c10, f[1]), lerp(c01, c11, f[1]), f[2]);
}

}  // namespace

// What every ray of a frame with effects shares.
struct EffectsContext {
  const Effects& effects;
  EffectFrame frame;
  const TransferFunction& tf;
  double dt, unit;
  std::shared_ptr<const PreIntegratedTable> preIntegrated;  // null unless asked for
  GradientMethod gradient = GradientMethod::Central;        // auto is central here: nothing approximated
  const GradientVolume* gradients = nullptr;                // precomputed only
  bool nearest = false;  // nearest-point sampling: precomputed gradients are read at the nearest voxel
};

void ReferenceRenderer::setVolume(const Block& block, StageTimer& timer) {
  auto scope = timer.measure(stage::upload);
  block_ = block;
  gradients_.newVolume();
  if (const SparseField* field = block_.data.sparse()) {
    field->pageRanges(pageMin_, pageMax_, pageGrid_);
    tilePages_ = field->tilePages();
  }
}

void ReferenceRenderer::render(const Camera& camera, const RenderParams& params, Image& image, StageTimer& timer) {
  std::vector<glm::dvec4> pixels;
  {
    auto scope = timer.measure(stage::render);
    pixels = renderDouble(camera, params, image.width(), image.height(), timer);
  }
  auto scope = timer.measure(stage::readback);
  std::transform(pixels.begin(), pixels.end(), image.pixels().begin(), [](const glm::dvec4& p) { return Rgba(p); });
}

std::vector<glm::dvec4> ReferenceRenderer::renderDouble(const Camera& camera, const RenderParams& params, int width,
                                                        int height, StageTimer& timer) const {
  if (block_.data.sparse()) return renderSparse(camera, params, width, height, timer);
  return dispatchVoxelType(block_.data.type(), [&](auto tag) {
    using T = typename decltype(tag)::type;
    return march(
        camera, params, width, height, timer,
        [&](const glm::dvec3& p) { return trilinear<T>(block_.data, block_.extent.dataLo, p); },
        [](const glm::dvec3&, bool) { return false; });
  });
}

// Sparse volumes: the field sampled where it has data; a sample in a page whose whole range
// the transfer function maps to exactly zero opacity adds exactly nothing and is not taken.
std::vector<glm::dvec4> ReferenceRenderer::renderSparse(const Camera& camera, const RenderParams& params, int width,
                                                        int height, StageTimer& timer) const {
  const SparseField& field = *block_.data.sparse();
  const glm::dvec3 origin(block_.fieldOrigin());  // positions are global, the field's lattice starts here
  const TransferFunction& tf = *params.transferFunction;
  std::vector<std::uint8_t> transparent(pageMin_.size());
  for (std::size_t i = 0; i < transparent.size(); ++i)
    transparent[i] = pageMin_[i] > pageMax_[i] || tf.transparentOver(pageMin_[i], pageMax_[i]);
  double skipped = 0, tilesSkipped = 0;
  std::int64_t lastSkipped = -1;  // count each page once per stretch of a ray
  auto pages = march(
      camera, params, width, height, timer, [&](const glm::dvec3& p) { return field.sample(p - origin); },
      [&](const glm::dvec3& p, bool firstOfRay) {
        if (firstOfRay) lastSkipped = -1;
        Index3 page;
        for (int a = 0; a < 3; ++a)
          page[a] =
              std::clamp<std::int64_t>(static_cast<std::int64_t>(p[a] - origin[a]) / kPageCells, 0, pageGrid_[a] - 1);
        const std::int64_t index = page.x + pageGrid_.x * (page.y + pageGrid_.y * page.z);
        if (!transparent[static_cast<std::size_t>(index)]) {
          lastSkipped = -1;
          return false;
        }
        if (index != lastSkipped) {
          skipped += 1;
          if (!tilePages_.empty()) tilesSkipped += tilePages_[static_cast<std::size_t>(index)];
          lastSkipped = index;
        }
        return true;
      });
  timer.count("macrocells_skipped", skipped);
  if (!tilePages_.empty()) {
    timer.count("tiles_skipped", tilesSkipped);
    timer.count("leaves_skipped", skipped - tilesSkipped);
  }
  return pages;
}

template <class ValueAt, class SkipPage>
std::vector<glm::dvec4> ReferenceRenderer::march(const Camera& camera, const RenderParams& params, int width,
                                                 int height, StageTimer& timer, const ValueAt& field,
                                                 const SkipPage& skipPage) const {
  const TransferFunction& tf = *params.transferFunction;
  const double dt = worldStep(block_.global, params.stepVoxels);
  const double unit = tf.unitDistanceOr(block_.global.minSpacing());
  const OwnedBox box = block_.extent.ownedBox();
  // Nearest: the value at the nearest lattice point (the interpolant there is that voxel).
  const bool nearest = params.interpolation == Interpolation::Nearest;
  const auto valueAt = [&](const glm::dvec3& p) { return field(nearest ? glm::floor(p + 0.5) : p); };
  const RayGenerator rays(camera, width, height);
  std::vector<glm::dvec4> pixels(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  double samples = 0;
  const Effects* effects = activeEffects(params);
  std::optional<EffectsContext> context;
  if (effects) {
    context.emplace(EffectsContext{*effects, effectFrame(*effects, block_.global), tf, dt, unit, {}});
    context->nearest = nearest;
    if (effects->preIntegrated) context->preIntegrated = cachedPreIntegratedTable(tf, dt, unit);
    if (effects->needsGradient()) {
      context->gradient = chooseGradient(effects->shading.gradient, block_.data, 0);
      context->gradients =
          gradients_.prepare(context->gradient, block_.data, block_.extent.dataLo, block_.global, timer);
    }
  }
  const bool mayskip = !effects || effects->skipsHiddenCells();
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const Ray worldRay = rays.ray(x, y);
      LatticeRay ray = toLattice(worldRay, block_.global, dt, camera.nearDistance);
      if (effects && effects->jitterSeed) jitterRay(ray, jitterFraction(*effects->jitterSeed, x, y));
      const SampleSpan span = ownedSpan(ray, box);
      glm::dvec4 sum(0.0);
      std::int64_t taken = 0;
      const std::size_t pixel =
          static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x);
      if (effects) {
        pixels[pixel] =
            traceEffects(ray, -worldRay.direction, span, valueAt, *context, taken,
                         [&](const glm::dvec3& p, bool firstOfRay) { return mayskip && skipPage(p, firstOfRay); });
        samples += static_cast<double>(taken);
        continue;
      }
      for (std::int64_t k = span.first; k <= span.last; ++k) {
        const glm::dvec3 p = samplePosition(ray, k);
        if (skipPage(p, k == span.first)) continue;
        ++taken;
        const double v = valueAt(p);
        if (!std::isfinite(v)) continue;  // documented policy: non-finite data is transparent
        const double alpha = tf.sampleAlpha(v, dt, unit);
        sum += (1.0 - sum.a) * glm::dvec4(tf.color(v) * alpha, alpha);
      }
      samples += static_cast<double>(taken);
      pixels[pixel] = sum;
    }
  timer.count("samples", samples);
  timer.count("rays", static_cast<double>(pixels.size()));
  return pixels;
}

template <class ValueAt, class SkipPage>
glm::dvec4 ReferenceRenderer::traceEffects(const LatticeRay& ray, const glm::dvec3& toEye, const SampleSpan& span,
                                           const ValueAt& valueAt, const EffectsContext& context, std::int64_t& taken,
                                           const SkipPage& skipPage) const {
  const Effects& effects = context.effects;
  const EffectFrame& frame = context.frame;
  const TransferFunction& tf = context.tf;
  const glm::dvec3 origin(0.0);
  auto at = [&](double j) { return ray.origin + j * ray.dt * ray.direction; };
  auto inVolume = [&](const glm::dvec3& p) {
    return glm::all(glm::greaterThanEqual(p, origin)) && glm::all(glm::lessThanEqual(p, frame.last));
  };
  auto gradientAt = [&](const glm::dvec3& p) {
    switch (context.gradient) {
      case GradientMethod::Trilinear:
        return trilinearGradient<double>([&](const glm::dvec3& corner) { return latticeValue(corner); }, p, origin,
                                         frame.last);
      case GradientMethod::Precomputed:
        return interpolatedGradient<double>(
            [&](const glm::dvec3& corner) {
              const Index3 local = Index3(corner) - context.gradients->dataLo;
              return context.gradients->at<double>(local.x, local.y, local.z);
            },
            context.nearest ? glm::floor(p + 0.5) : p, origin, frame.last);
      default:
        return centralGradient<double>(valueAt, p, origin, frame.last);
    }
  };
  auto shade = [&](const glm::dvec3& rgb, double alpha, const glm::dvec3& p) {
    if (!effects.shading.enabled || !(alpha > 0.0)) return rgb;  // a transparent sample adds nothing lit
    return shadePremultiplied(rgb, alpha, gradientAt(p), frame.spacing, toEye, effects.shading, frame.lights);
  };
  if (effects.mode == RayMode::MaximumIntensity) {
    double highest = -std::numeric_limits<double>::infinity();
    for (std::int64_t k = span.first; k <= span.last; ++k) {
      const glm::dvec3 p = samplePosition(ray, k);
      if (isClipped(frame.planes, p)) continue;
      ++taken;
      const double v = valueAt(p);
      if (std::isfinite(v)) highest = std::max(highest, v);
    }
    if (!std::isfinite(highest)) return glm::dvec4(0.0);
    const double alpha = tf.opacity(highest);
    return glm::dvec4(tf.color(highest) * alpha, alpha);
  }
  if (effects.mode == RayMode::Isosurface) {
    // Sample j of the span is lattice sample span.first + j; the crossing between samples
    // k - 1 and k belongs to the block that owns k.
    auto sampleAt = [&](std::int64_t j) {
      const glm::dvec3 p = samplePosition(ray, span.first + j);
      if ((j < 0 && !inVolume(p)) || isClipped(frame.planes, p)) return std::numeric_limits<double>::quiet_NaN();
      if (j >= 0) ++taken;
      return valueAt(p);
    };
    const auto hit = firstIsoCrossing<double>(effects.isoValue, span.count(), sampleAt, [&](double s) {
      return valueAt(at(static_cast<double>(span.first) + s));
    });
    if (!hit) return glm::dvec4(0.0);
    return glm::dvec4(shade(tf.color(effects.isoValue), 1.0, at(static_cast<double>(span.first) + *hit)), 1.0);
  }
  glm::dvec4 sum(0.0);
  for (std::int64_t k = span.first; k <= span.last; ++k) {
    const glm::dvec3 p = samplePosition(ray, k);
    if (isClipped(frame.planes, p) || skipPage(p, k == span.first)) continue;
    ++taken;
    const double v = valueAt(p);
    if (!std::isfinite(v)) continue;  // documented policy: non-finite data is transparent
    glm::dvec4 c;
    if (effects.preIntegrated) {
      // The neighbours' values, their positions clamped into the volume.
      const double before = valueAt(glm::clamp(samplePosition(ray, k - 1), origin, frame.last));
      const double after = valueAt(glm::clamp(samplePosition(ray, k + 1), origin, frame.last));
      c = preIntegratedSample(*context.preIntegrated, before, v, after);
    } else {
      const double alpha = tf.sampleAlpha(v, context.dt, context.unit);
      c = glm::dvec4(tf.color(v) * alpha, alpha);
    }
    c = glm::dvec4(shade(glm::dvec3(c), c.a, p), c.a);
    sum += (1.0 - sum.a) * c;
  }
  return sum;
}

double ReferenceRenderer::latticeValue(const glm::dvec3& p) const {
  if (const SparseField* field = block_.data.sparse()) return field->sample(p - glm::dvec3(block_.fieldOrigin()));
  const Index3 local = Index3(p) - block_.extent.dataLo;
  return block_.data.value(local.x, local.y, local.z);
}

void registerReferenceBackend(BackendRegistry& registry) {
  registry.addType<ReferenceRenderer>("reference", 0,
                                      "serial double-precision ray caster, the oracle for every other backend");
}

}  // namespace vl3
