// Transfer function: validation, JSON in ParaView's convention, exact evaluation
// (for the reference) and the tabulated per-sample form (for float backends).
#include "vl3/render/transfer_function.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "vl3/error.hpp"
#include "vl3/io.hpp"

namespace vl3 {
namespace {

template <class Point>
void checkSorted(const std::vector<Point>& points, const std::string& source, const std::string& key) {
  if (points.empty()) fail(source, "'" + key + "' needs at least one control point");
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!std::isfinite(points[i].value))
      fail(source, "'" + key + "' point " + std::to_string(i) + " has a non-finite data value");
    if (i > 0 && points[i].value < points[i - 1].value)
      fail(source, "'" + key + "' points are not sorted by data value: point " + std::to_string(i) + " (" +
                       std::to_string(points[i].value) + ") comes after " + std::to_string(points[i - 1].value));
  }
}

void checkUnit(double v, const std::string& source, const std::string& key, std::size_t index) {
  if (!(v >= 0.0 && v <= 1.0))
    fail(source,
         "'" + key + "' point " + std::to_string(index) + " has value " + std::to_string(v) + " outside [0, 1]");
}

// Piecewise-linear evaluation, constant beyond the end points; at a zero-width
// step the right-hand value applies.
template <class Point, class Get>
auto evaluate(const std::vector<Point>& points, double v, Get get) {
  const auto upper =
      std::upper_bound(points.begin(), points.end(), v, [](double x, const Point& p) { return x < p.value; });
  if (upper == points.begin()) return get(points.front());
  if (upper == points.end()) return get(points.back());
  const Point& b = *upper;
  const Point& a = *(upper - 1);
  const double f = (v - a.value) / (b.value - a.value);
  return get(a) + f * (get(b) - get(a));
}

std::vector<double> numbers(const nlohmann::json& row, std::size_t expected, const std::string& source,
                            const std::string& key, std::size_t index) {
  if (!row.is_array() || row.size() != expected)
    fail(source, "'" + key + "' point " + std::to_string(index) + " must be an array of " + std::to_string(expected) +
                     " numbers");
  std::vector<double> values;
  for (const auto& item : row) {
    if (!item.is_number()) fail(source, "'" + key + "' point " + std::to_string(index) + " holds a non-number");
    values.push_back(item.get<double>());
  }
  return values;
}

}  // namespace

TransferFunction::TransferFunction(std::vector<ColorPoint> color, std::vector<OpacityPoint> opacity,
                                   std::optional<double> unitDistance, const std::string& source)
    : color_(std::move(color)), opacity_(std::move(opacity)), unitDistance_(unitDistance) {
  checkSorted(color_, source, "color");
  checkSorted(opacity_, source, "opacity");
  for (std::size_t i = 0; i < color_.size(); ++i)
    for (int c = 0; c < 3; ++c) checkUnit(color_[i].rgb[c], source, "color", i);
  for (std::size_t i = 0; i < opacity_.size(); ++i) checkUnit(opacity_[i].alpha, source, "opacity", i);
  if (unitDistance_ && !(*unitDistance_ > 0.0 && std::isfinite(*unitDistance_)))
    fail(source, "'unit_distance' must be a positive number, got " + std::to_string(*unitDistance_));
}

TransferFunction TransferFunction::fromJson(const nlohmann::json& json, const std::string& source) {
  if (!json.is_object()) fail(source, "a transfer function must be a JSON object");
  for (const auto& [key, value] : json.items())
    if (key != "color" && key != "opacity" && key != "unit_distance")
      fail(source, "unknown key '" + key + "' (expected color, opacity, unit_distance)");
  if (!json.contains("color") || !json["color"].is_array())
    fail(source, "'color' must be an array of [value, r, g, b]");
  if (!json.contains("opacity") || !json["opacity"].is_array())
    fail(source, "'opacity' must be an array of [value, alpha]");
  std::vector<ColorPoint> color;
  for (std::size_t i = 0; i < json["color"].size(); ++i) {
    const auto v = numbers(json["color"][i], 4, source, "color", i);
    color.push_back({v[0], {v[1], v[2], v[3]}});
  }
  std::vector<OpacityPoint> opacity;
  for (std::size_t i = 0; i < json["opacity"].size(); ++i) {
    const auto v = numbers(json["opacity"][i], 2, source, "opacity", i);
    opacity.push_back({v[0], v[1]});
  }
  std::optional<double> unit;
  if (json.contains("unit_distance")) {
    if (!json["unit_distance"].is_number()) fail(source, "'unit_distance' must be a number");
    unit = json["unit_distance"].get<double>();
  }
  return TransferFunction(std::move(color), std::move(opacity), unit, source);
}

TransferFunction TransferFunction::fromFile(const std::string& path) {
  const std::string text = readTextFile(path);
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    fail(path, std::string("not valid JSON: ") + e.what());
  }
  return fromJson(json, path);
}

TransferFunction TransferFunction::ramp(double lo, double hi, double maxOpacity) {
  if (!(hi > lo)) hi = lo + 1.0;
  const double mid = 0.5 * (lo + hi);
  return TransferFunction({{lo, {0.23, 0.30, 0.75}}, {mid, {0.87, 0.87, 0.87}}, {hi, {0.71, 0.02, 0.15}}},
                          {{lo, 0.0}, {hi, maxOpacity}}, std::nullopt, "default transfer function");
}

glm::dvec3 TransferFunction::color(double value) const {
  return evaluate(color_, value, [](const ColorPoint& p) { return p.rgb; });
}

double TransferFunction::opacity(double value) const {
  return evaluate(opacity_, value, [](const OpacityPoint& p) { return p.alpha; });
}

bool TransferFunction::transparentOver(double lo, double hi) const {
  // Opacity is piecewise linear between its points and constant beyond them.
  if (opacity(lo) != 0.0 || opacity(hi) != 0.0) return false;
  return std::none_of(opacity_.begin(), opacity_.end(),
                      [&](const OpacityPoint& p) { return p.value > lo && p.value < hi && p.alpha != 0.0; });
}

double TransferFunction::extinction(double value, double unitDistance) const {
  return -std::log1p(-opacity(value)) / unitDistance;
}

double TransferFunction::sampleAlpha(double value, double dt, double unitDistance) const {
  return -std::expm1(-extinction(value, unitDistance) * dt);
}

double TransferFunction::domainMin() const { return std::min(color_.front().value, opacity_.front().value); }
double TransferFunction::domainMax() const { return std::max(color_.back().value, opacity_.back().value); }

nlohmann::json TransferFunction::toJson() const {
  nlohmann::json json;
  for (const auto& p : color_) json["color"].push_back({p.value, p.rgb.r, p.rgb.g, p.rgb.b});
  for (const auto& p : opacity_) json["opacity"].push_back({p.value, p.alpha});
  if (unitDistance_) json["unit_distance"] = *unitDistance_;
  return json;
}

bool SampleTable::anyVisible(double vmin, double vmax) const {
  const double last = static_cast<double>(entries.size() - 2);
  auto position = [&](double v) { return std::clamp((v - lo) * static_cast<double>(scale), 0.0, last); };
  // lookup() reads entries floor(x) and floor(x) + 1; widen by one for float rounding.
  const auto first = static_cast<std::size_t>(std::max(0.0, std::floor(position(vmin)) - 1.0));
  const auto end = static_cast<std::size_t>(std::min(last, std::floor(position(vmax)) + 2.0)) + 1;
  return nonZeroPrefix[end] - nonZeroPrefix[first] > 0;
}

SampleTable buildSampleTable(const TransferFunction& tf, double dt, double unitDistance, int size) {
  SampleTable table;
  const double lo = tf.domainMin();
  const double hi = tf.domainMax();
  table.lo = static_cast<float>(lo);
  table.scale = hi > lo ? static_cast<float>((size - 1) / (hi - lo)) : 0.0f;
  if (hi <= lo) size = 1;
  table.entries.resize(static_cast<std::size_t>(size));
  table.nonZeroPrefix.assign(static_cast<std::size_t>(size) + 1, 0);
  for (int i = 0; i < size; ++i) {
    const double v = size > 1 ? lo + (hi - lo) * i / (size - 1) : lo;
    const double alpha = tf.sampleAlpha(v, dt, unitDistance);
    const glm::dvec3 rgb = tf.color(v) * alpha;
    table.entries[static_cast<std::size_t>(i)] = glm::vec4(glm::vec3(rgb), static_cast<float>(alpha));
    table.nonZeroPrefix[static_cast<std::size_t>(i) + 1] =
        table.nonZeroPrefix[static_cast<std::size_t>(i)] + (alpha > 0.0 ? 1 : 0);
  }
  table.entries.push_back(table.entries.back());  // padding: entry i + 1 always exists
  return table;
}

}  // namespace vl3
