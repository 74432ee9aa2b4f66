// Random inputs for the mirror tests, drawn from fixed seeds so a failure repeats.
#include "mirror_cases.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "vl3/render/macro_cells.hpp"

namespace vl3::test {
namespace {

using Random = std::mt19937;

double uniform(Random& random, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(random); }
int uniformInt(Random& random, int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(random); }

// A box of lattice samples inside the volume, with its upper faces owned at random.
Brick randomBrick(Random& random, const Index3& dims) {
  Brick brick;
  for (int a = 0; a < 3; ++a) {
    // Large enough that most rays cross it, and sometimes the whole volume.
    const int last = static_cast<int>(dims[a]) - 1;
    const int lo = uniformInt(random, 0, last / 3);
    const int hi = std::max(lo + 1, uniformInt(random, last - last / 3, last));
    brick.dataLo[a] = lo;
    brick.dims[a] = hi - lo + 1;
    brick.box.lo[a] = lo;
    brick.box.hi[a] = hi;
    brick.box.closedHi[a] = uniformInt(random, 0, 1) == 1;
  }
  return brick;
}

// `count` cases from `make`, drawn in order from one generator.
template <class Make>
auto drawCases(int count, std::uint32_t seed, Make make) {
  Random random(seed);
  std::vector<decltype(make(random, 0))> cases;
  for (int i = 0; i < count; ++i) cases.push_back(make(random, i));
  return cases;
}

}  // namespace

LatticeRay RayCase::ray(int px, int py) const {
  return toLattice(RayGenerator(camera, width, height).ray(px, py), global, dt, camera.nearDistance);
}

std::vector<RayCase> randomRayCases(int count, std::uint32_t seed) {
  return drawCases(count, seed, [](Random& random, int i) {
    RayCase c;
    c.global.dims = {uniformInt(random, 2, 70), uniformInt(random, 2, 70), uniformInt(random, 2, 70)};
    c.global.spacing = {uniform(random, 0.2, 3.0), uniform(random, 0.2, 3.0), uniform(random, 0.2, 3.0)};
    c.global.origin = {uniform(random, -50, 50), uniform(random, -50, 50), uniform(random, -50, 50)};
    c.width = uniformInt(random, 8, 40);
    c.height = uniformInt(random, 8, 40);
    const auto projection = i % 3 == 2 ? Projection::Orthographic : Projection::Perspective;
    c.camera = orbitCamera(c.global, uniform(random, 0, 360), uniform(random, -80, 80),
                           static_cast<double>(c.width) / c.height, projection, uniform(random, 10, 60));
    // Some cameras sit inside the volume, where tNear clips samples.
    if (i % 4 == 3) c.camera.eye = c.global.origin + glm::dvec3(c.global.dims - Index3(1)) * c.global.spacing * 0.4;
    c.camera.nearDistance = i % 5 == 4 ? uniform(random, 0.0, 20.0) : 0.0;
    c.dt = worldStep(c.global, uniform(random, 0.3, 2.5));
    c.brick = randomBrick(random, c.global.dims);
    return c;
  });
}

std::size_t expectRaysAsTheOriginal(const RayCase& c, std::uint32_t seed, const std::vector<std::int64_t>& first,
                                    const std::vector<std::int64_t>& last, const std::vector<double>& jitter) {
  std::size_t owned = 0;
  for (int py = 0; py < c.height; ++py)
    for (int px = 0; px < c.width; ++px) {
      const auto i = static_cast<std::size_t>(py * c.width + px);
      const SampleSpan span = ownedSpan(c.ray(px, py), c.brick.box);
      const bool same = span.count() == 0 ? last[i] < first[i] : first[i] == span.first && last[i] == span.last;
      if (!same || jitter[i] != jitterFraction(seed, px, py)) {
        ADD_FAILURE() << "pixel " << px << "," << py << ": device span " << first[i] << ".." << last[i] << ", C++ "
                      << span.first << ".." << span.last << "; jitter " << jitter[i] << " against "
                      << jitterFraction(seed, px, py);
        return owned;
      }
      owned += span.count() > 0;
    }
  return owned;
}

std::vector<WalkCase> randomWalkCases(int count, std::uint32_t seed) {
  return drawCases(count, seed, [](Random& random, int) {
    WalkCase w;
    w.grid = {uniformInt(random, 1, 9), uniformInt(random, 1, 9), uniformInt(random, 1, 9)};
    for (int a = 0; a < 3; ++a) {
      const auto side = static_cast<double>(w.grid[a] * kMacroCellSize);
      w.start[a] = static_cast<float>(uniform(random, 0.0, side));
      // Axis-parallel rays (a zero step) are part of the walk's rules.
      w.delta[a] = uniformInt(random, 0, 5) == 0 ? 0.0f : static_cast<float>(uniform(random, -1.5, 1.5));
    }
    w.count = uniformInt(random, 1, 400);
    return w;
  });
}

std::vector<std::int32_t> walkSequence(const WalkCase& w, int steps) {
  const std::vector<std::uint8_t> flags(static_cast<std::size_t>(w.grid.x * w.grid.y * w.grid.z), kSampleCell);
  CellWalk walk(w.grid, flags.data(), w.start, w.delta, w.count);
  std::vector<std::int32_t> sequence;
  for (int i = 0; i < steps; ++i) {
    sequence.push_back(static_cast<std::int32_t>(walk.cellIndex()));
    sequence.push_back(static_cast<std::int32_t>(std::max<std::int64_t>(walk.lastSample(), -1)));
    walk.advance();
  }
  return sequence;
}

std::vector<ShadeCase> randomShadeCases(int count, std::uint32_t seed) {
  return drawCases(count, seed, [](Random& random, int i) {
    ShadeCase c;
    c.alpha = static_cast<float>(uniform(random, 0.0, 1.0));
    for (int a = 0; a < 3; ++a) {
      c.rgb[a] = c.alpha * static_cast<float>(uniform(random, 0.0, 1.0));
      // Some gradients fall below the threshold, some vanish.
      c.gradient[a] = i % 7 == 6 ? 0.0f : static_cast<float>(uniform(random, -40.0, 40.0) * uniform(random, 0, 1));
      c.toEye[a] = static_cast<float>(uniform(random, -1.0, 1.0));
    }
    c.toEye = glm::normalize(c.toEye);
    return c;
  });
}

std::vector<float> packShadeCases(const std::vector<ShadeCase>& cases) {
  std::vector<float> packed;
  for (const auto& c : cases)
    for (const float v : {c.rgb.x, c.rgb.y, c.rgb.z, c.alpha, c.gradient.x, c.gradient.y, c.gradient.z, c.toEye.x,
                          c.toEye.y, c.toEye.z})
      packed.push_back(v);
  return packed;
}

ShadeScene::ShadeScene() {
  effects.shading.enabled = true;
  effects.shading.gradientThreshold = 2.0;
  effects.shading.shininess = 17.0;
  effects.shading.lights = {{{0, 0, 0}, 0.8}, {{1, -2, 0.5}, 0.6}, {{-0.3, 0.2, -1}, 0.4}};
}

device::Vl3Effects ShadeScene::constants(const std::string& backend) const {
  return deviceEffects(effects, global, TransferFunction::ramp(0, 1), nullptr, backend);
}

void expectShadedAsTheOriginal(const ShadeScene& scene, const std::vector<ShadeCase>& cases,
                               const std::vector<double>& lit) {
  std::vector<glm::vec4> lights;
  for (const auto& light : effectFrame(scene.effects, scene.global).lights) lights.emplace_back(light);
  int changed = 0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const ShadeCase& c = cases[i];
    const glm::vec3 expected = shadePremultiplied<float>(c.rgb, c.alpha, c.gradient, glm::vec3(scene.global.spacing),
                                                         c.toEye, scene.effects.shading, lights);
    for (int a = 0; a < 3; ++a)
      if (std::abs(lit[3 * i + static_cast<std::size_t>(a)] - expected[a]) > 1e-6) {
        ADD_FAILURE() << "case " << i << " channel " << a << ": device " << lit[3 * i + static_cast<std::size_t>(a)]
                      << ", C++ " << expected[a];
        return;
      }
    changed += expected != c.rgb;
  }
  EXPECT_GT(changed, static_cast<int>(cases.size() / 2)) << "most cases must be lit";
}

}  // namespace vl3::test
