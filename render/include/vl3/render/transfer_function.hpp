// Transfer function in ParaView's convention: piecewise-linear colour and opacity
// over data values, opacity meaning what accumulates over `unit_distance` world units.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

namespace vl3 {

struct ColorPoint {
  double value;
  glm::dvec3 rgb;
};
struct OpacityPoint {
  double value;
  double alpha;
};

class TransferFunction {
 public:
  // Validates: at least one point each, values finite and non-decreasing,
  // colour and alpha in [0, 1], unit distance positive. Throws vl3::Error naming `source`.
  TransferFunction(std::vector<ColorPoint> color, std::vector<OpacityPoint> opacity, std::optional<double> unitDistance,
                   const std::string& source = "transfer function");

  static TransferFunction fromJson(const nlohmann::json& json, const std::string& source);
  static TransferFunction fromFile(const std::string& path);
  // The default: a colour ramp with opacity rising linearly over [lo, hi].
  static TransferFunction ramp(double lo, double hi, double maxOpacity = 0.25);

  glm::dvec3 color(double value) const;
  double opacity(double value) const;  // alpha over one unit distance
  // True when opacity is exactly 0 for every value in [lo, hi] (what may be skipped exactly).
  bool transparentOver(double lo, double hi) const;
  // Extinction per world unit, sigma = -ln(1 - alpha) / unit distance (infinite at alpha 1).
  double extinction(double value, double unitDistance) const;
  // Per-sample alpha 1 - exp(-sigma dt), via expm1 so tiny steps keep their opacity.
  double sampleAlpha(double value, double dt, double unitDistance) const;

  // The stated unit distance, or the fallback (one voxel spacing) when none was given.
  double unitDistanceOr(double fallback) const { return unitDistance_.value_or(fallback); }
  double domainMin() const;
  double domainMax() const;
  nlohmann::json toJson() const;

 private:
  std::vector<ColorPoint> color_;
  std::vector<OpacityPoint> opacity_;
  std::optional<double> unitDistance_;
};

// Per-sample colour and alpha tabulated for one step size, for float backends.
// Premultiplied RGBA at `size` evenly spaced values, linearly interpolated; one
// padding entry (a copy of the last) follows, so entry i + 1 always exists.
struct SampleTable {
  float lo = 0.0f;
  float scale = 0.0f;  // entries per data unit
  std::vector<glm::vec4> entries;
  std::vector<std::int32_t> nonZeroPrefix;  // nonZeroPrefix[i] = entries below i with alpha > 0

  glm::vec4 lookup(float value) const {
    float x = (value - lo) * scale;
    const float last = static_cast<float>(entries.size() - 2);
    x = x < 0.0f ? 0.0f : (x > last ? last : x);
    const auto i = static_cast<std::size_t>(x);
    const float f = x - static_cast<float>(i);
    return entries[i] + f * (entries[i + 1] - entries[i]);
  }
  // True when lookup() can return a non-zero alpha for some value in [vmin, vmax].
  bool anyVisible(double vmin, double vmax) const;
};

SampleTable buildSampleTable(const TransferFunction& tf, double dt, double unitDistance, int size = 4096);

}  // namespace vl3
