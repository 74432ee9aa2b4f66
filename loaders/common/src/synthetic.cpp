// Procedural volumes. The field is a fixed sum of smooth waves at several scales,
// so it fills the value range and every voxel matters, like the paper's data set.
#include "vl3/loaders/synthetic.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "vl3/error.hpp"

namespace vl3 {

double marschnerLobb(double x, double y, double z) {
  constexpr double fM = 6.0;
  constexpr double alpha = 0.25;
  const double r = std::sqrt(x * x + y * y);
  const double rho = std::cos(2.0 * std::numbers::pi * fM * std::cos(std::numbers::pi * r / 2.0));
  return (1.0 - std::sin(std::numbers::pi * z / 2.0) + alpha * (1.0 + rho)) / (2.0 * (1.0 + alpha));
}

namespace {

constexpr int kOctaves = 4;

// Octave o of the field is weight_o * wave(o, 0, x) * wave(o, 1, y) * wave(o, 2, z):
// separable, so a whole volume needs only per-axis tables.
double fieldWave(int octave, int axis, double u) {
  constexpr double twoPi = 2.0 * std::numbers::pi;
  const double frequency = 1.5 * std::pow(2.0, octave);
  const double phase = (0.7 * octave + 0.3) * (1.0 + 0.3 * axis + 0.1 * axis * axis);
  return std::sin(twoPi * frequency * u + phase);
}

double fieldWeight(int octave) { return std::pow(0.5, octave); }

double fieldNorm() {
  double norm = 0.0;
  for (int o = 0; o < kOctaves; ++o) norm += fieldWeight(o);
  return norm;
}

}  // namespace

double syntheticField(double x, double y, double z) {
  double sum = 0.0;
  for (int o = 0; o < kOctaves; ++o)
    sum += fieldWeight(o) * fieldWave(o, 0, x) * fieldWave(o, 1, y) * fieldWave(o, 2, z);
  return 0.5 + 0.5 * sum / fieldNorm();
}

SparseField makeSparseBlobs(const Geometry& geometry, const LatticeWindow& window) {
  const Index3& dims = geometry.dims;
  checkedVoxelCount(dims, "synthetic:sparse");
  const double radius = 0.1 * static_cast<double>(dims.x);
  std::vector<glm::dvec3> centres;
  std::uint64_t state = 0x9e3779b97f4a7c15ull;  // a fixed LCG: the same blobs on every rank
  auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  for (int b = 0; b < 12; ++b) {
    glm::dvec3 c;
    for (int a = 0; a < 3; ++a)
      c[a] = radius + uniform() * std::max(0.0, static_cast<double>(dims[a] - 1) - 2 * radius);
    centres.push_back(c);
  }
  const glm::dvec3 size(dims);
  // The strongest blob's falloff times the field (non-negative, so one evaluation suffices).
  auto value = [&](const glm::dvec3& p) {
    double falloff = 0.0;
    for (const auto& c : centres) falloff = std::max(falloff, 1.0 - glm::dot(p - c, p - c) / (radius * radius));
    return falloff > 0.0 ? static_cast<float>(falloff * syntheticField(p.x / size.x, p.y / size.y, p.z / size.z))
                         : 0.0f;
  };
  SparseField field(windowGeometry(geometry, window));
  LevelSource source;
  source.dims = dims;
  source.explicitPage = [&](const Index3& page) {
    const glm::dvec3 lo(page * Index3(kPageCells)), hi = lo + glm::dvec3(kPageCells - 1);
    for (const auto& c : centres)
      if (glm::length(glm::clamp(c, lo, hi) - c) < radius) return true;
    return false;
  };
  source.constant = [](const Index3&) { return 0.0f; };
  source.value = [&](const Index3& p) { return value(glm::dvec3(p)); };
  field.addLevel(windowOf(source, window));
  return field;
}

Volume makeSyntheticVolume(const std::string& name, const Index3& dims, VoxelType type) {
  return makeSyntheticRegion(name, dims, type, Index3(0), dims - Index3(1));
}

Volume makeSyntheticRegion(const std::string& name, const Index3& dims, VoxelType type, const Index3& lo,
                           const Index3& hi) {
  const bool centred = name == "marschner-lobb";  // it lives on [-1, 1]^3
  if (!centred && name != "field") {
    fail("synthetic:" + name, "unknown synthetic volume '" + name + "' (known: marschner-lobb, field)");
  }
  checkedVoxelCount(dims, "synthetic:" + name);
  Geometry geometry;
  geometry.dims = hi - lo + Index3(1);
  geometry.origin = glm::dvec3(lo);
  Volume volume(geometry, type);
  const double scale = dispatchVoxelType(type, [](auto tag) {
    using T = typename decltype(tag)::type;
    return isFloatVoxel<T> ? 1.0 : static_cast<double>(std::numeric_limits<T>::max());
  });
  auto coordinate = [&](std::int64_t i, int axis) {
    const double u = dims[axis] > 1 ? static_cast<double>(i) / static_cast<double>(dims[axis] - 1) : 0.5;
    return centred ? 2.0 * u - 1.0 : u;
  };
  // Per-axis tables keep generation linear in the voxel count with few transcendentals.
  std::vector<double> waves[kOctaves][3];
  for (int a = 0; a < 3; ++a)
    for (int o = 0; o < kOctaves; ++o)
      for (std::int64_t i = lo[a]; i <= hi[a]; ++i) waves[o][a].push_back(fieldWave(o, a, coordinate(i, a)));
  std::vector<double> sinZ, rhoXY;
  const Index3 n = geometry.dims;
  for (std::int64_t z = lo.z; z <= hi.z; ++z) sinZ.push_back(std::sin(std::numbers::pi * coordinate(z, 2) / 2.0));
  if (centred)
    for (std::int64_t y = lo.y; y <= hi.y; ++y)
      for (std::int64_t x = lo.x; x <= hi.x; ++x)
        rhoXY.push_back(marschnerLobb(coordinate(x, 0), coordinate(y, 1), 0.0));
  double weights[kOctaves];
  for (int o = 0; o < kOctaves; ++o) weights[o] = fieldWeight(o) / fieldNorm();
  auto sample = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
    if (centred) {
      // marschnerLobb(x, y, z) = marschnerLobb(x, y, 0) - sin(pi z / 2) / (2 (1 + alpha)).
      return rhoXY[static_cast<std::size_t>(x + n.x * y)] - sinZ[static_cast<std::size_t>(z)] / 2.5;
    }
    double sum = 0.0;
    for (int o = 0; o < kOctaves; ++o)
      sum += weights[o] * waves[o][0][static_cast<std::size_t>(x)] * waves[o][1][static_cast<std::size_t>(y)] *
             waves[o][2][static_cast<std::size_t>(z)];
    return 0.5 + 0.5 * sum;
  };
  dispatchVoxelType(type, [&](auto tag) {
    using T = typename decltype(tag)::type;
    T* out = volume.mutableVoxels<T>();
    for (std::int64_t z = 0; z < n.z; ++z)
      for (std::int64_t y = 0; y < n.y; ++y)
        for (std::int64_t x = 0; x < n.x; ++x) {
          const double v = sample(x, y, z) * scale;
          out[volume.linearIndex(x, y, z)] = static_cast<T>(isFloatVoxel<T> ? v : std::round(v));
        }
  });
  return volume;
}

}  // namespace vl3
