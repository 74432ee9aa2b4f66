// TBB renderer: float ray casting parallel over 16x16 image tiles, early ray
// termination, and empty-space skipping over macro-cells classified per render.
#include <tbb/blocked_range2d.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>

#include "simd_march.hpp"
#include "vl3/registry.hpp"
#include "vl3/render/backend_support.hpp"
#include "vl3/render/effects.hpp"
#include "vl3/render/frame_tables.hpp"
#include "vl3/render/macro_cells.hpp"
#include "vl3/render/sampling.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {
namespace {

constexpr int kTile = 16;

// Voxel types the SIMD paths gather (32-bit integers take the scalar path).
template <class T>
inline constexpr bool kSimdType = sizeof(T) <= 2 || std::is_same_v<T, float>;

struct Counters {
  double samples = 0, cellsSkipped = 0, tilesSkipped = 0, terminated = 0;
  PixelRect covered;         // the pixels this thread left not transparent...
  double coveredPixels = 0;  // ...and how many of them
};

// Nearest-point sampling: the interpolant at the rounded position is that voxel's value.
inline float nearestPoint(float x) { return std::floor(x + 0.5f); }

// Trilinear interpolation in block-local voxel coordinates (or the nearest voxel).
template <class T>
class Sampler {
 public:
  Sampler(const Volume& data, bool nearest) : voxels_(data.voxels<T>()), nearest_(nearest) {
    const Index3& n = data.dims();
    strideY_ = n.x;
    strideZ_ = n.x * n.y;
    for (int a = 0; a < 3; ++a) last_[a] = static_cast<int>(std::max<std::int64_t>(n[a] - 2, 0));
    nextX_ = n.x > 1 ? 1 : 0;
    nextY_ = n.y > 1 ? strideY_ : 0;
    nextZ_ = n.z > 1 ? strideZ_ : 0;
  }

  float operator()(float x, float y, float z) const {
    if (nearest_) {
      x = nearestPoint(x);
      y = nearestPoint(y);
      z = nearestPoint(z);
    }
    const int ix = std::clamp(static_cast<int>(x), 0, last_[0]);
    const int iy = std::clamp(static_cast<int>(y), 0, last_[1]);
    const int iz = std::clamp(static_cast<int>(z), 0, last_[2]);
    const float fx = nextX_ ? x - static_cast<float>(ix) : 0.0f;
    const float fy = nextY_ ? y - static_cast<float>(iy) : 0.0f;
    const float fz = nextZ_ ? z - static_cast<float>(iz) : 0.0f;
    const T* p = voxels_ + (ix + strideY_ * iy + strideZ_ * iz);
    const auto v = [p](std::int64_t offset) { return static_cast<float>(p[offset]); };
    const float c00 = v(0) + fx * (v(nextX_) - v(0));
    const float c10 = v(nextY_) + fx * (v(nextY_ + nextX_) - v(nextY_));
    const float c01 = v(nextZ_) + fx * (v(nextZ_ + nextX_) - v(nextZ_));
    const float c11 = v(nextZ_ + nextY_) + fx * (v(nextZ_ + nextY_ + nextX_) - v(nextZ_ + nextY_));
    const float c0 = c00 + fy * (c10 - c00);
    const float c1 = c01 + fy * (c11 - c01);
    return c0 + fz * (c1 - c0);
  }

  // trilinearGradient (gradients.hpp) from the corners this sampler blends, read once: the
  // same cell and corner values as the generic rule wherever a sample lies in the data.
  glm::vec3 cellGradient(float x, float y, float z) const {
    const int ix = std::clamp(static_cast<int>(x), 0, last_[0]);
    const int iy = std::clamp(static_cast<int>(y), 0, last_[1]);
    const int iz = std::clamp(static_cast<int>(z), 0, last_[2]);
    const float fx = nextX_ ? std::clamp(x - static_cast<float>(ix), 0.0f, 1.0f) : 0.0f;
    const float fy = nextY_ ? std::clamp(y - static_cast<float>(iy), 0.0f, 1.0f) : 0.0f;
    const float fz = nextZ_ ? std::clamp(z - static_cast<float>(iz), 0.0f, 1.0f) : 0.0f;
    const T* p = voxels_ + (ix + strideY_ * iy + strideZ_ * iz);
    const float c000 = static_cast<float>(p[0]), c100 = static_cast<float>(p[nextX_]);
    const float c010 = static_cast<float>(p[nextY_]), c110 = static_cast<float>(p[nextY_ + nextX_]);
    const float c001 = static_cast<float>(p[nextZ_]), c101 = static_cast<float>(p[nextZ_ + nextX_]);
    const float c011 = static_cast<float>(p[nextZ_ + nextY_]), c111 = static_cast<float>(p[nextZ_ + nextY_ + nextX_]);
    if constexpr (isFloatVoxel<T>) {
      if (!std::isfinite(c000 + c100 + c010 + c110 + c001 + c101 + c011 + c111)) return glm::vec3(0.0f);
    }
    const auto lerp = [](float a, float b, float t) { return a + t * (b - a); };
    return {lerp(lerp(c100 - c000, c110 - c010, fy), lerp(c101 - c001, c111 - c011, fy), fz),
            lerp(lerp(c010 - c000, c110 - c100, fx), lerp(c011 - c001, c111 - c101, fx), fz),
            lerp(lerp(c001 - c000, c101 - c100, fx), lerp(c011 - c010, c111 - c110, fx), fy)};
  }

 private:
  const T* voxels_;
  bool nearest_;
  std::int64_t strideY_ = 0, strideZ_ = 0;
  std::int64_t nextX_ = 0, nextY_ = 0, nextZ_ = 0;
  int last_[3] = {0, 0, 0};
};

// A sparse field sampled at positions on its lattice (the scalar path; one brick per sample).
class SparseSampler {
 public:
  SparseSampler(const SparseField& field, bool nearest) : field_(field), nearest_(nearest) {}
  float operator()(float x, float y, float z) const {
    if (nearest_) return field_.sample(glm::vec3(nearestPoint(x), nearestPoint(y), nearestPoint(z)));
    return field_.sample(glm::vec3(x, y, z));
  }
  // The field's points at the cell's corners (lattice bounds lo, hi): the generic rule.
  glm::vec3 cellGradient(const glm::vec3& p, const glm::vec3& lo, const glm::vec3& hi) const {
    return trilinearGradient<float>([&](const glm::vec3& corner) { return field_.sample(corner); }, p, lo, hi);
  }

 private:
  const SparseField& field_;
  bool nearest_;
};

// A frame's effects in the block's float coordinates (positions relative to its `lo`).
struct TbbEffects {
  const Effects* effects = nullptr;
  std::vector<glm::vec4> planes, lights;
  glm::vec3 spacing{1.0f}, lo{0.0f}, hi{0.0f};              // the whole volume's index bounds, block-local
  std::shared_ptr<const PreIntegratedTable> preIntegrated;  // preint only
  glm::vec3 isoColour{0.0f};
  float iso = 0.0f;
  GradientMethod gradient = GradientMethod::Central;  // shading only; never auto
  const GradientVolume* gradients = nullptr;          // precomputed only
  bool nearest = false;  // nearest-point sampling: precomputed gradients are read at the nearest voxel
};

TbbEffects tbbEffects(const Effects& effects, const Geometry& global, const glm::dvec3& lo, const TransferFunction& tf,
                      double dt, double unit) {
  TbbEffects fx;
  fx.effects = &effects;
  const EffectFrame frame = effectFrame(effects, global);
  for (const glm::dvec4& plane : frame.planes)  // dot(n, p + lo) > w  <=>  dot(n, p) > w - dot(n, lo)
    fx.planes.emplace_back(glm::vec3(plane), static_cast<float>(plane.w - glm::dot(glm::dvec3(plane), lo)));
  for (const glm::dvec4& light : frame.lights) fx.lights.emplace_back(light);
  fx.spacing = glm::vec3(frame.spacing);
  fx.lo = glm::vec3(-lo);
  fx.hi = glm::vec3(frame.last - lo);
  if (effects.preIntegrated) fx.preIntegrated = cachedPreIntegratedTable(tf, dt, unit);
  fx.iso = static_cast<float>(effects.isoValue);
  fx.isoColour = glm::vec3(tf.color(effects.isoValue));
  return fx;
}

// A ray whose effects the SIMD march takes: the frame's effects, the direction back to the eye,
// and the march's view of both (its lights set for this ray).
struct MarchedRay {
  const TbbEffects& fx;
  glm::vec3 toEye;
  tbb_backend::MarchEffects view;
};

// The frame's part of the march's view of its effects (marchesEffects).
tbb_backend::MarchEffects marchEffects(const TbbEffects& fx) {
  tbb_backend::MarchEffects view;
  view.shade = fx.effects->shading.enabled;
  view.planeCount = static_cast<int>(fx.planes.size());
  for (std::size_t i = 0; i < fx.planes.size(); ++i)
    for (int c = 0; c < 4; ++c) view.planes[i][c] = fx.planes[i][c];
  view.gradient = fx.gradient == GradientMethod::Precomputed ? tbb_backend::SimdGradient::Precomputed
                  : fx.gradient == GradientMethod::Trilinear ? tbb_backend::SimdGradient::Trilinear
                                                             : tbb_backend::SimdGradient::Central;
  if (fx.gradients) {
    view.gradients = fx.gradients->components.data();
    view.gradientScale = static_cast<float>(fx.gradients->scale);
  }
  for (int a = 0; a < 3; ++a) {
    view.lo[a] = fx.lo[a];
    view.hi[a] = fx.hi[a];
    view.inverseSpacing[a] = 1.0f / fx.spacing[a];
  }
  const Shading& shading = fx.effects->shading;
  view.ambient = static_cast<float>(shading.ambient);
  view.diffuse = static_cast<float>(shading.diffuse);
  view.specular = static_cast<float>(shading.specular);
  view.threshold = static_cast<float>(shading.gradientThreshold);
  view.shininess = static_cast<float>(shading.shininess);
  if (shading.shininess == std::floor(shading.shininess) && shading.shininess <= 1024.0)
    view.wholeShininess = static_cast<int>(shading.shininess);
  view.lightCount = static_cast<int>(fx.lights.size());
  if (fx.preIntegrated) {
    view.preIntegrated.entries = &fx.preIntegrated->floatEntries[0].x;
    view.preIntegrated.size = fx.preIntegrated->size;
    view.preIntegrated.lo = static_cast<float>(fx.preIntegrated->lo);
    view.preIntegrated.scale = static_cast<float>(fx.preIntegrated->scale);
  }
  return view;
}

// This ray's lights: toward each (a headlight: toward the eye) and halfway to the eye.
void aimLights(tbb_backend::MarchEffects& view, const TbbEffects& fx, const glm::vec3& toEye) {
  for (std::size_t i = 0; i < fx.lights.size(); ++i) {
    const glm::vec4& light = fx.lights[i];
    const glm::vec3 toLight = light.x == 0.0f && light.y == 0.0f && light.z == 0.0f ? toEye : glm::vec3(light);
    const glm::vec3 halfway = glm::normalize(toLight + toEye);
    for (int a = 0; a < 3; ++a) {
      view.toLight[i][a] = toLight[a];
      view.halfway[i][a] = halfway[a];
    }
    view.intensity[i] = light.w;
  }
}

// Whether the SIMD march takes this frame's effects itself (else the scalar effects path does):
// emission-absorption with shading, clip planes, pre-integration or any of them, at most
// kSimdLights lights and kSimdPlanes planes.
bool marchesEffects(const TbbEffects& fx) {
  const Effects& e = *fx.effects;
  return (e.shading.enabled || !e.clipPlanes.empty() || e.preIntegrated) && e.mode == RayMode::EmissionAbsorption &&
         fx.lights.size() <= static_cast<std::size_t>(tbb_backend::kSimdLights) &&
         fx.planes.size() <= static_cast<std::size_t>(tbb_backend::kSimdPlanes) && !fx.nearest;
}

// Calls f with the ray mode and shading as compile-time constants: one variant per pair.
template <class F>
auto withEffectVariant(const Effects& effects, const F& f) {
  auto withShade = [&](auto mode) {
    return effects.shading.enabled ? f(mode, std::true_type{}) : f(mode, std::false_type{});
  };
  switch (effects.mode) {
    case RayMode::MaximumIntensity:
      return withShade(std::integral_constant<RayMode, RayMode::MaximumIntensity>{});
    case RayMode::Isosurface:
      return withShade(std::integral_constant<RayMode, RayMode::Isosurface>{});
    case RayMode::EmissionAbsorption:
      break;
  }
  return withShade(std::integral_constant<RayMode, RayMode::EmissionAbsorption>{});
}

class TbbRenderer final : public Renderer {
 public:
  std::string name() const override { return "tbb"; }
  // The frame record's "device": the CPU path the last render took.
  std::string deviceName() const override { return "CPU, " + path_ + " path"; }
  Capabilities capabilities() const override { return {false, true, true}; }

  void setVolume(const Block& block, StageTimer& timer) override {
    auto scope = timer.measure(stage::upload);
    block_ = block;
    cells_ = MacroCells(block_.data);
    tables_.newVolume();
    gradients_.newVolume();
    isa_ = tbb_backend::chosenSimdIsa();
    if (const SparseField* field = block_.data.sparse()) {
      sparseLayout_ = tbb_backend::sparseSimdLayout(*field);
      useSimd_ = sparseLayout_.usable && isa_ != tbb_backend::SimdIsa::Scalar;
      return;
    }
    layout_ = tbb_backend::simdLayout(block_.data);
    useSimd_ = layout_.usable && isa_ != tbb_backend::SimdIsa::Scalar;
  }

  void render(const Camera& camera, const RenderParams& params, Image& image, StageTimer& timer) override {
    auto scope = timer.measure(stage::render);
    const TransferFunction& tf = *params.transferFunction;
    const double dt = worldStep(block_.global, params.stepVoxels);
    const Effects* effects = activeEffects(params);
    const double unit = tf.unitDistanceOr(block_.global.minSpacing());
    const bool preIntegratedCells = effects && effects->preIntegrated && !block_.data.sparse();
    const SampleTable& table = tables_.prepare(tf, dt, unit, effects, timer, [&](const SampleTable& built) {
      if (preIntegratedCells)
        cells_.classifyPreIntegrated(*cachedPreIntegratedTable(tf, dt, unit));
      else
        cells_.classify(built);
    });
    const glm::dvec3 lo(block_.data.sparse() ? block_.fieldOrigin() : block_.extent.dataLo);
    std::optional<TbbEffects> fx;
    if (effects) {
      fx = tbbEffects(*effects, block_.global, lo, tf, dt, unit);
      if (effects->needsGradient()) {
        fx->gradient = chooseGradient(effects->shading.gradient, block_.data, hostGradientBudget());
        fx->gradients = gradients_.prepare(fx->gradient, block_.data, block_.extent.dataLo, block_.global, timer);
      }
      fx->nearest = params.interpolation == Interpolation::Nearest;
    }
    const TbbEffects* fxPointer = fx ? &*fx : nullptr;
    // The AVX2 samplers interpolate; nearest-point sampling takes the scalar path.
    const bool nearest = params.interpolation == Interpolation::Nearest;
    simdThisRender_ = useSimd_ && !nearest;
    const bool simdType =
        dispatchVoxelType(block_.data.type(), [](auto tag) { return kSimdType<typename decltype(tag)::type>; });
    effectsInMarch_ = fxPointer && simdThisRender_ && !block_.data.sparse() && simdType && marchesEffects(*fxPointer);
    const bool marchable = fxPointer && simdThisRender_ && !block_.data.sparse() && simdType &&
                           fxPointer->planes.size() <= static_cast<std::size_t>(tbb_backend::kSimdPlanes);
    mipInMarch_ = marchable && fxPointer->effects->mode == RayMode::MaximumIntensity;
    isoInMarch_ = marchable && fxPointer->effects->mode == RayMode::Isosurface;
    if (effectsInMarch_ || mipInMarch_ || isoInMarch_) marchEffects_ = marchEffects(*fxPointer);
    const bool preIntegratedRays = fxPointer && fxPointer->effects->preIntegrated;
    if ((mipInMarch_ || isoInMarch_ || (effectsInMarch_ && !preIntegratedRays)) && isa_ == tbb_backend::SimdIsa::Avx512)
      path_ = "avx512";
    else
      path_ = effectsInMarch_ || mipInMarch_ || isoInMarch_ ? "avx2"
                                                            : pathOf(fxPointer && fxPointer->effects->actsOnSamples());
    Counters total = block_.data.sparse() ? renderWith<float>(SparseSampler(*block_.data.sparse(), nearest), lo, camera,
                                                              params, table, dt, image, fxPointer)
                                          : dispatchVoxelType(block_.data.type(), [&](auto tag) {
                                              using T = typename decltype(tag)::type;
                                              return renderWith<T>(Sampler<T>(block_.data, nearest), lo, camera, params,
                                                                   table, dt, image, fxPointer);
                                            });
    timer.count("samples", total.samples);
    timer.count("rays", static_cast<double>(image.pixelCount()));
    timer.count("macrocells_skipped", total.cellsSkipped);
    timer.count("macrocells_empty", static_cast<double>(cells_.emptyCount()));
    if (cells_.marksTiles()) {
      timer.count("tiles_skipped", total.tilesSkipped);
      timer.count("leaves_skipped", total.cellsSkipped - total.tilesSkipped);
    }
    timer.count("rays_terminated_early", total.terminated);
  }

 private:
  // The path a render takes: effects that act on samples, nearest points, a block the SIMD
  // layout cannot address and 32-bit integers are scalar; sparse fields sample 8 lanes.
  std::string pathOf(bool effectsOnSamples) const {
    const bool simdType = block_.data.sparse() || dispatchVoxelType(block_.data.type(), [](auto tag) {
                            return kSimdType<typename decltype(tag)::type>;
                          });
    if (!simdThisRender_ || effectsOnSamples || !simdType) return "scalar";
    if (block_.data.sparse()) return "avx2";
    return tbb_backend::simdIsaName(isa_);
  }

  // Positions are sampled relative to `lo`: the block's first voxel, or its field's first point.
  template <class T, class SamplerType>
  Counters renderWith(const SamplerType& sampler, const glm::dvec3& lo, const Camera& camera,
                      const RenderParams& params, const SampleTable& table, double dt, Image& image,
                      const TbbEffects* fx) const {
    const RayGenerator rays(camera, image.width(), image.height());
    const OwnedBox box = block_.extent.ownedBox();
    // Rays outside the block's footprint meet none of its samples: only their pixels are
    // cleared (at 8 ranks a block covers a third of the frame or less).
    const PixelRect footprint = blockFootprint(block_, camera, image.width(), image.height());
    const auto threshold = static_cast<float>(params.earlyTermination);
    tbb::combinable<Counters> counters;
    // --threads: an arena of that many threads (a rank's share of the cores); 0: all cores.
    tbb::task_arena arena(params.threads > 0 ? params.threads : tbb::task_arena::automatic);
    arena.execute([&] {
      tbb::parallel_for(
          tbb::blocked_range2d<int>(0, image.height(), kTile, 0, image.width(), kTile),
          [&](const tbb::blocked_range2d<int>& tile) {
            Counters& local = counters.local();
            // The march's view of the effects, copied once a tile; each ray sets its own lights.
            std::optional<MarchedRay> marched;
            if (effectsInMarch_) marched.emplace(MarchedRay{*fx, glm::vec3(0.0f), marchEffects_});
            for (int y = tile.rows().begin(); y < tile.rows().end(); ++y)
              for (int x = tile.cols().begin(); x < tile.cols().end(); ++x) {
                if (!footprint.contains(x, y)) {
                  image.at(x, y) = Rgba(0.0f);
                  continue;
                }
                const Ray worldRay = rays.ray(x, y);
                LatticeRay ray = toLattice(worldRay, block_.global, dt, camera.nearDistance);
                if (fx && fx->effects->jitterSeed) jitterRay(ray, jitterFraction(*fx->effects->jitterSeed, x, y));
                // Jitter alone only moves where rays start: the plain (AVX2) path takes it.
                if (marched) {
                  marched->toEye = glm::vec3(-worldRay.direction);
                  aimLights(marched->view, *fx, marched->toEye);
                }
                const Rgba colour =
                    !fx || !fx->effects->actsOnSamples() || marched
                        ? castRay<T>(sampler, lo, ray, box, table, threshold, local, marched ? &*marched : nullptr)
                        : withEffectVariant(*fx->effects, [&](auto mode, auto shade) {
                            return castRayEffects<T, SamplerType, decltype(mode)::value, decltype(shade)::value>(
                                sampler, lo, ray, glm::vec3(-worldRay.direction), box, table, threshold, *fx, local);
                          });
                image.at(x, y) = colour;
                if (colour != Rgba(0.0f)) local.covered = unite(local.covered, {x, y, x + 1, y + 1});
              }
          });
    });
    Counters sum;
    counters.combine_each([&](const Counters& c) {
      sum.samples += c.samples;
      sum.cellsSkipped += c.cellsSkipped;
      sum.tilesSkipped += c.tilesSkipped;
      sum.terminated += c.terminated;
      sum.covered = unite(sum.covered, c.covered);
      sum.coveredPixels += c.coveredPixels;
    });
    // Compositors send only these pixels (Image::active).
    image.setActive(sum.covered, sum.coveredPixels);
    return sum;
  }

  // Marches the owned samples cell by cell: empty cells are jumped over, the samples
  // of the others are composited front to back until the alpha threshold. Colour is
  // accumulated as C += T c, T *= 1 - a (the premultiplied "over"), which keeps the
  // loop-carried dependency to one multiply per sample.
  // `marched`: the SIMD march takes the effects (marchesEffects), its scalar groups as the
  // effects path does.
  template <class T, class SamplerType>
  Rgba castRay(const SamplerType& sampler, const glm::dvec3& lo, const LatticeRay& ray, const OwnedBox& box,
               const SampleTable& table, float threshold, Counters& counters, const MarchedRay* marched) const {
    const SampleSpan span = ownedSpan(ray, box);
    if (span.count() == 0) return Rgba(0.0f);
    // Sample positions relative to lo in float: p(j) = start + j * delta, j = k - first.
    const glm::vec3 start(samplePosition(ray, span.first) - lo);
    const glm::vec3 delta(ray.direction * ray.dt);
    const glm::vec4* entries = table.entries.data();
    const float tableLo = table.lo, tableScale = table.scale;
    const auto tableLast = static_cast<float>(table.entries.size() - 2);  // last entry is padding
    const float minTransmittance = 1.0f - threshold;
    const tbb_backend::TableView tableView{&entries[0].x, tableLo, tableScale, tableLast};

    tbb_backend::RayState state;  // shared by the scalar and the AVX2 path
    // Composites colour c of sample j (lit, where the march shades); true once the ray is opaque enough.
    auto composite = [&](glm::vec4 c, std::int64_t j) {
      if (marched && marched->view.shade && c.a > 0.0f) {
        const glm::vec3 p = start + static_cast<float>(j) * delta;
        c = glm::vec4(
            shadePremultiplied<float>(glm::vec3(c), c.a, gradientOf(sampler, marched->fx, p), marched->fx.spacing,
                                      marched->toEye, marched->fx.effects->shading, marched->fx.lights),
            c.a);
      }
      for (int channel = 0; channel < 4; ++channel) state.colour[channel] += state.transmittance * c[channel];
      state.transmittance -= state.transmittance * c.a;  // see simd_march.cpp: T - T a
      ++state.taken;
      return state.transmittance <= minTransmittance;
    };
    const PreIntegratedTable* preIntegrated = marched ? marched->fx.preIntegrated.get() : nullptr;
    auto valueAt = [&](const glm::vec3& p) { return sampler(p.x, p.y, p.z); };
    auto scalarSample = [&](std::int64_t j) {
      const auto jf = static_cast<float>(j);
      if (marched && isClipped(marched->fx.planes, start + jf * delta)) return false;  // neither taken nor seen
      const float v = valueAt(start + jf * delta);
      if constexpr (isFloatVoxel<T>) {
        if (!std::isfinite(v)) return false;  // documented policy: non-finite data is transparent
      }
      if (preIntegrated) {  // castRayEffects' rule: the neighbours clamped into the volume
        const TbbEffects& effects = marched->fx;
        const float before = valueAt(glm::clamp(start + (jf - 1.0f) * delta, effects.lo, effects.hi));
        const float after = valueAt(glm::clamp(start + (jf + 1.0f) * delta, effects.lo, effects.hi));
        return composite(preIntegratedSample(*preIntegrated, before, v, after), j);
      }
      const float x = std::min(std::max((v - tableLo) * tableScale, 0.0f), tableLast);
      const int i = static_cast<int>(x);
      const float f = x - static_cast<float>(i);
      return composite(entries[i] + f * (entries[i + 1] - entries[i]), j);
    };
    auto finish = [&](bool terminated) {
      counters.samples += static_cast<double>(state.taken);
      counters.terminated += terminated ? 1 : 0;
      return Rgba(state.colour[0], state.colour[1], state.colour[2], 1.0f - state.transmittance);
    };

    const float startArray[3] = {start.x, start.y, start.z}, deltaArray[3] = {delta.x, delta.y, delta.z};
    // Samples j .. last of one run; true once the ray is opaque enough.
    auto run = [&](std::int64_t j, std::int64_t last) {
      if constexpr (std::is_same_v<SamplerType, SparseSampler>) {
        if (simdThisRender_)
          return tbb_backend::marchSparseRun(sparseLayout_, startArray, deltaArray, j, last, tableView,
                                             minTransmittance, state) == tbb_backend::RunEnd::Opaque;
      } else if constexpr (kSimdType<T>) {
        const T* voxels = block_.data.voxels<T>();
        auto avx2Run = [&](std::int64_t from, std::int64_t to) {
          auto march = [&] {
            if (preIntegrated)
              return tbb_backend::marchPreIntegratedRun(voxels, layout_, startArray, deltaArray, from, to,
                                                        marched->view, minTransmittance, state);
            return marched ? tbb_backend::marchEffectsRun(voxels, layout_, startArray, deltaArray, from, to, tableView,
                                                          marched->view, minTransmittance, state)
                           : tbb_backend::marchRun(voxels, layout_, startArray, deltaArray, from, to, tableView,
                                                   minTransmittance, state);
          };
          auto end = tbb_backend::RunEnd::Done;
          while ((end = march()) == tbb_backend::RunEnd::NeedsScalar)
            // Near the very end of the data a 32-bit gather would overrun: that group runs in scalar code.
            for (const std::int64_t groupEnd = std::min(to, from + 7); from <= groupEnd; ++from)
              if (scalarSample(from)) return true;
          return end == tbb_backend::RunEnd::Opaque;
        };
        // Pre-integration keeps the AVX2 march on the AVX-512 path too.
        if (simdThisRender_ && isa_ == tbb_backend::SimdIsa::Avx512 && !preIntegrated) {
          auto march16 = [&](std::int64_t& from) {
            return marched ? tbb_backend::marchEffectsRun16(voxels, layout_, startArray, deltaArray, from, last,
                                                            tableView, marched->view, minTransmittance, state)
                           : tbb_backend::marchRun16(voxels, layout_, startArray, deltaArray, from, last, tableView,
                                                     minTransmittance, state);
          };
          return inGroupsOf16(j, last, march16, avx2Run) == tbb_backend::RunEnd::Opaque;
        }
        if (simdThisRender_) return avx2Run(j, last);
      }
      for (; j <= last; ++j)
        if (scalarSample(j)) return true;
      return false;
    };
    return finish(walkRuns(start, delta, span.count(), skipsCells(marched ? marched->fx.effects : nullptr, delta),
                           counters, run));
  }

  // Samples first .. last on the AVX-512 path: `wide(from)` marches 16 lanes a group from `from`;
  // a group it cannot take (NeedsScalar) goes to `narrow(from, to)` as the AVX2 path takes it (its
  // groups start at the same samples, so the result stays the AVX2 path's bit for bit), which
  // says whether the ray is done. Opaque once done; else wide's last end.
  template <class Wide, class Narrow>
  static tbb_backend::RunEnd inGroupsOf16(std::int64_t first, std::int64_t last, const Wide& wide,
                                          const Narrow& narrow) {
    auto end = tbb_backend::RunEnd::Done;
    while ((end = wide(first)) == tbb_backend::RunEnd::NeedsScalar) {
      const std::int64_t groupEnd = std::min(last, first + 15);
      if (narrow(first, groupEnd)) return tbb_backend::RunEnd::Opaque;
      first = groupEnd + 1;
    }
    return end;
  }

  // Whether a ray stepping by `delta` jumps over empty cells: plain rays and emission-absorption
  // do; pre-integrated rays do on dense data, where the cells were classified by its table
  // (MacroCells::classifyPreIntegrated), while a step reaches no further than the cells around.
  bool skipsCells(const Effects* effects, const glm::vec3& delta) const {
    if (cells_.emptyCount() == 0) return false;
    if (!effects || effects->skipsHiddenCells()) return true;
    const glm::vec3 reach = glm::abs(delta);
    return effects->preIntegrated && effects->mode == RayMode::EmissionAbsorption && !block_.data.sparse() &&
           std::max({reach.x, reach.y, reach.z}) <= kMaxPreIntegratedStep;
  }

  // Walks the macro-cells the samples 0 .. count - 1 cross, front to back: with `skip`, empty
  // cells are jumped over (and counted), and each stretch of consecutive non-empty cells is
  // one run(first, last), so sampling runs in long stretches; without, one run covers all.
  // True as soon as a run says the ray is opaque enough.
  template <class Run>
  bool walkRuns(const glm::vec3& start, const glm::vec3& delta, std::int64_t count, bool skip, Counters& counters,
                const Run& run) const {
    CellWalk walk(cells_.grid(), cells_.emptyFlags().data(), start, delta, count);
    // Counted in registers and added once per ray: an add per cell to the shared counters
    // would chain every skipped cell through memory.
    std::int64_t skipped = 0, tiles = 0;
    bool opaque = false;
    std::int64_t j = 0;
    while (j < count && !opaque) {
      if (const std::uint8_t flag = walk.flag(); skip && flag != kSampleCell) {
        ++skipped;
        static_assert(kSkipCell >> 1 == 0 && kSkipTile >> 1 == 1, "a tile adds one, a leaf none");
        tiles += flag >> 1;
        j = std::max(j, walk.lastSample() + 1);  // a cell may hold no sample at all
        walk.advance();
        continue;
      }
      std::int64_t last = skip ? walk.lastSample() : count - 1;
      walk.advance();
      while (last + 1 < count && !walk.empty()) {
        last = std::max(last, walk.lastSample());
        walk.advance();
      }
      last = std::max(last, j);
      opaque = run(j, last);
      j = last + 1;
    }
    counters.cellsSkipped += static_cast<double>(skipped);
    counters.tilesSkipped += static_cast<double>(tiles);
    return opaque;
  }

  // The gradient of a shaded sample at block-local p by the frame's rule (gradients.hpp).
  template <class SamplerType>
  static glm::vec3 gradientOf(const SamplerType& sampler, const TbbEffects& fx, const glm::vec3& p) {
    switch (fx.gradient) {
      case GradientMethod::Trilinear:
        if constexpr (std::is_same_v<SamplerType, SparseSampler>)
          return sampler.cellGradient(p, fx.lo, fx.hi);
        else
          return sampler.cellGradient(p.x, p.y, p.z);
      case GradientMethod::Precomputed:  // block-local positions index the block's gradient volume
        return interpolatedGradient<float>(
            [&](const glm::vec3& c) {
              return fx.gradients->at<float>(static_cast<std::int64_t>(c.x), static_cast<std::int64_t>(c.y),
                                             static_cast<std::int64_t>(c.z));
            },
            fx.nearest ? glm::floor(p + 0.5f) : p, fx.lo, fx.hi);
      default:
        return centralGradient<float>([&](const glm::vec3& q) { return sampler(q.x, q.y, q.z); }, p, fx.lo, fx.hi);
    }
  }

  // castRay with the scene's effects: the variant for its ray mode and shading, scalar.
  template <class T, class SamplerType, RayMode kMode, bool kShade>
  Rgba castRayEffects(const SamplerType& sampler, const glm::dvec3& lo, const LatticeRay& ray, const glm::vec3& toEye,
                      const OwnedBox& box, const SampleTable& table, float threshold, const TbbEffects& fx,
                      Counters& counters) const {
    const SampleSpan span = ownedSpan(ray, box);
    if (span.count() == 0) return Rgba(0.0f);
    const glm::vec3 start(samplePosition(ray, span.first) - lo);
    const glm::vec3 delta(ray.direction * ray.dt);
    const std::int64_t count = span.count();
    auto at = [&](float j) { return start + j * delta; };
    auto value = [&](const glm::vec3& p) { return sampler(p.x, p.y, p.z); };
    auto inVolume = [&](const glm::vec3& p) {
      return glm::all(glm::greaterThanEqual(p, fx.lo)) && glm::all(glm::lessThanEqual(p, fx.hi));
    };
    auto gradientAt = [&](const glm::vec3& p) { return gradientOf(sampler, fx, p); };
    auto shade = [&](const glm::vec3& rgb, float alpha, const glm::vec3& p) {
      if constexpr (!kShade) return rgb;
      if (!(alpha > 0.0f)) return rgb;  // a transparent sample adds nothing lit: no gradient for it
      return shadePremultiplied<float>(rgb, alpha, gradientAt(p), fx.spacing, toEye, fx.effects->shading, fx.lights);
    };
    std::int64_t taken = 0;
    auto finish = [&](const Rgba& pixel, bool terminated) {
      counters.samples += static_cast<double>(taken);
      counters.terminated += terminated ? 1 : 0;
      return pixel;
    };
    if constexpr (kMode == RayMode::MaximumIntensity) {
      float highest = -std::numeric_limits<float>::infinity();
      auto takeMaximum = [&](std::int64_t j) {
        const glm::vec3 p = at(static_cast<float>(j));
        if (isClipped(fx.planes, p)) return;
        ++taken;
        if (const float v = value(p); std::isfinite(v)) highest = std::max(highest, v);
      };
      std::int64_t j = 0;
      const float startArray[3] = {start.x, start.y, start.z}, deltaArray[3] = {delta.x, delta.y, delta.z};
      if constexpr (kSimdType<T> && !std::is_same_v<SamplerType, SparseSampler>) {
        if (mipInMarch_) {
          const T* voxels = block_.data.voxels<T>();
          // Samples from .. to in groups of 8; a group whose gathers would overrun, here.
          auto avx2Maximum = [&](std::int64_t from, std::int64_t to) {
            while (tbb_backend::marchMaximumRun(voxels, layout_, startArray, deltaArray, from, to, marchEffects_,
                                                highest, taken) == tbb_backend::RunEnd::NeedsScalar)
              for (const std::int64_t groupEnd = std::min(to, from + 7); from <= groupEnd; ++from) takeMaximum(from);
          };
          if (isa_ == tbb_backend::SimdIsa::Avx512) {
            auto maximum16 = [&](std::int64_t& from) {
              return tbb_backend::marchMaximumRun16(voxels, layout_, startArray, deltaArray, from, count - 1,
                                                    marchEffects_, highest, taken);
            };
            inGroupsOf16(0, count - 1, maximum16, [&](std::int64_t from, std::int64_t to) {
              avx2Maximum(from, to);
              return false;  // a maximum never ends a ray early
            });
          } else {
            avx2Maximum(0, count - 1);
          }
          j = count;
        }
      }
      for (; j < count; ++j) takeMaximum(j);
      return finish(std::isfinite(highest) ? table.lookup(highest) : Rgba(0.0f), false);  // the MIP table
    } else if constexpr (kMode == RayMode::Isosurface) {
      auto sampleAt = [&](std::int64_t j) {
        const glm::vec3 p = at(static_cast<float>(j));
        if ((j < 0 && !inVolume(p)) || isClipped(fx.planes, p)) return std::numeric_limits<float>::quiet_NaN();
        if (j >= 0) ++taken;
        return value(p);
      };
      const auto valueAlong = [&](float s) { return value(at(s)); };
      std::optional<float> hit;
      if constexpr (kSimdType<T> && !std::is_same_v<SamplerType, SparseSampler>) {
        if (isoInMarch_) {
          const T* voxels = block_.data.voxels<T>();
          const float startArray[3] = {start.x, start.y, start.z}, deltaArray[3] = {delta.x, delta.y, delta.z};
          float before = sampleAt(-1);
          std::int64_t later = -1;
          // The crossing among samples from .. to, in groups of 8; a group whose gathers would overrun, here.
          auto avx2Crossing = [&](std::int64_t from, std::int64_t to) {
            for (auto end = tbb_backend::RunEnd::NeedsScalar; end == tbb_backend::RunEnd::NeedsScalar && later < 0;) {
              end = tbb_backend::marchIsoRun(voxels, layout_, startArray, deltaArray, from, to, marchEffects_, fx.iso,
                                             before, later, taken);
              if (end != tbb_backend::RunEnd::NeedsScalar) break;
              for (const std::int64_t groupEnd = std::min(to, from + 7); from <= groupEnd && later < 0; ++from) {
                const float now = sampleAt(from);
                if (std::isfinite(before) && std::isfinite(now) && crossesIso(before, now, fx.iso)) later = from;
                before = now;
              }
            }
          };
          if (isa_ == tbb_backend::SimdIsa::Avx512) {
            auto crossing16 = [&](std::int64_t& from) {
              return tbb_backend::marchIsoRun16(voxels, layout_, startArray, deltaArray, from, count - 1, marchEffects_,
                                                fx.iso, before, later, taken);
            };
            inGroupsOf16(0, count - 1, crossing16, [&](std::int64_t from, std::int64_t to) {
              avx2Crossing(from, to);
              return later >= 0;
            });
          } else {
            avx2Crossing(0, count - 1);
          }
          if (later >= 0)
            hit =
                refineIsoCrossing<float>(valueAlong, static_cast<float>(later - 1), static_cast<float>(later), fx.iso);
          if (!hit) return finish(Rgba(0.0f), false);
          return finish(Rgba(shade(fx.isoColour, 1.0f, at(*hit)), 1.0f), true);
        }
      }
      hit = firstIsoCrossing<float>(fx.iso, count, sampleAt, valueAlong);
      if (!hit) return finish(Rgba(0.0f), false);
      return finish(Rgba(shade(fx.isoColour, 1.0f, at(*hit)), 1.0f), true);
    } else {
      glm::vec3 colour(0.0f);
      float transmittance = 1.0f;
      const float minTransmittance = 1.0f - threshold;
      // True once the ray is opaque enough to stop.
      auto sampleAt = [&](std::int64_t j) {
        const glm::vec3 p = at(static_cast<float>(j));
        if (isClipped(fx.planes, p)) return false;
        ++taken;
        const float v = value(p);
        if (!std::isfinite(v)) return false;  // documented policy: non-finite data is transparent
        glm::vec4 c;
        if (fx.effects->preIntegrated) {
          const auto jf = static_cast<float>(j);
          const float before = value(glm::clamp(at(jf - 1.0f), fx.lo, fx.hi));
          const float after = value(glm::clamp(at(jf + 1.0f), fx.lo, fx.hi));
          c = preIntegratedSample(*fx.preIntegrated, before, v, after);
        } else {
          c = table.lookup(v);
        }
        colour += transmittance * shade(glm::vec3(c), c.a, p);
        transmittance -= transmittance * c.a;  // see simd_march.cpp: T - T a
        return transmittance <= minTransmittance;
      };
      const bool terminated = walkRuns(start, delta, count, skipsCells(fx.effects, delta), counters,
                                       [&](std::int64_t j, std::int64_t last) {
                                         for (; j <= last; ++j)
                                           if (sampleAt(j)) return true;
                                         return false;
                                       });
      return finish(Rgba(colour, 1.0f - transmittance), terminated);
    }
  }

  Block block_;
  MacroCells cells_;
  FrameTables tables_{true};  // the sample table and the cells' classification (by pre-integration's table
                              // where a frame has it), kept while they hold
  GradientVolumes gradients_;
  tbb_backend::SimdLayout layout_;
  tbb_backend::SparseSimdLayout sparseLayout_;
  tbb_backend::SimdIsa isa_ = tbb_backend::SimdIsa::Scalar;  // VL3_TBB_ISA's, or the widest here
  std::string path_ = "scalar";                              // the last render's
  bool useSimd_ = false;
  bool simdThisRender_ = false;  // useSimd_ unless this render samples nearest points
  bool effectsInMarch_ = false;  // this render's effects run in the AVX2 march (marchesEffects)
  bool mipInMarch_ = false;      // this render's maximum runs in the SIMD march (up to kSimdPlanes planes)
  bool isoInMarch_ = false;      // this render's iso crossing is found in the SIMD march (up to kSimdPlanes planes)
  tbb_backend::MarchEffects marchEffects_;
};

}  // namespace

// The path VL3_TBB_ISA asks for (or the widest here), and the others this CPU runs.
std::vector<std::string> tbbPaths() {
  std::string line = "SIMD path: ";
  try {
    line += tbb_backend::simdIsaName(tbb_backend::chosenSimdIsa());
  } catch (const Error& error) {
    line += error.what();
  }
  line += " (this CPU runs";
  for (const auto isa : {tbb_backend::SimdIsa::Avx512, tbb_backend::SimdIsa::Avx2})
    if (tbb_backend::cpuRuns(isa)) line += std::string(" ") + tbb_backend::simdIsaName(isa) + ",";
  return {line + " scalar; VL3_TBB_ISA picks one)"};
}

void registerTbbBackend(BackendRegistry& registry) {
  BackendRegistry::Entry entry;
  entry.name = "tbb";
  entry.priority = 10;
  entry.summary = "CPU ray caster on oneTBB: float, tiles, early termination, empty-space skipping";
  entry.factory = [](const BackendOptions&) -> std::unique_ptr<Renderer> { return std::make_unique<TbbRenderer>(); };
  entry.details = tbbPaths;
  registry.add(std::move(entry));
}

}  // namespace vl3
