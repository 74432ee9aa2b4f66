// Transfer functions: ParaView-style JSON, piecewise-linear evaluation, opacity
// per unit distance, and the validation errors users see.
#include "vl3/render/transfer_function.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "vl3/error.hpp"

namespace vl3 {
namespace {

using nlohmann::json;

TransferFunction parse(const std::string& text) { return TransferFunction::fromJson(json::parse(text), "tf.json"); }

std::string errorOf(const std::string& text) {
  try {
    parse(text);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(TransferFunction, PiecewiseLinearAndClampedOutside) {
  const auto tf = parse(R"({"color": [[0, 0, 0, 0], [10, 1, 0.5, 0]], "opacity": [[2, 0], [6, 0.8]]})");
  EXPECT_DOUBLE_EQ(tf.opacity(4.0), 0.4);
  EXPECT_DOUBLE_EQ(tf.opacity(-5.0), 0.0);
  EXPECT_DOUBLE_EQ(tf.opacity(100.0), 0.8);
  EXPECT_DOUBLE_EQ(tf.color(5.0).r, 0.5);
  EXPECT_DOUBLE_EQ(tf.color(5.0).g, 0.25);
}

TEST(TransferFunction, OpacityIsPerUnitDistance) {
  const auto tf = parse(R"({"color": [[0, 1, 1, 1]], "opacity": [[0, 0.5]], "unit_distance": 2.0})");
  // Over one unit distance (2 world units) the accumulated alpha is the stated 0.5.
  const double oneStep = tf.sampleAlpha(0.0, 2.0, tf.unitDistanceOr(1.0));
  EXPECT_NEAR(oneStep, 0.5, 1e-15);
  // Four steps of 0.5 world units compose to the same alpha.
  const double quarter = tf.sampleAlpha(0.0, 0.5, tf.unitDistanceOr(1.0));
  EXPECT_NEAR(1.0 - std::pow(1.0 - quarter, 4), 0.5, 1e-14);
}

TEST(TransferFunction, TinyStepsKeepTheirOpacity) {
  const auto tf = parse(R"({"color": [[0, 1, 1, 1]], "opacity": [[0, 0.3]]})");
  const double sigma = -std::log(0.7);
  EXPECT_NEAR(tf.sampleAlpha(0.0, 1e-9, 1.0) / (sigma * 1e-9), 1.0, 1e-8);
}

TEST(TransferFunction, FullyOpaquePointSaturates) {
  const auto tf = parse(R"({"color": [[0, 1, 1, 1]], "opacity": [[0, 1.0]]})");
  EXPECT_EQ(tf.sampleAlpha(0.0, 0.01, 1.0), 1.0);
}

TEST(TransferFunction, ZeroWidthStepTakesTheRightValue) {
  const auto tf = parse(R"({"color": [[0, 1, 1, 1]], "opacity": [[0, 0], [5, 0], [5, 1], [9, 1]]})");
  EXPECT_EQ(tf.opacity(4.999), 0.0);
  EXPECT_EQ(tf.opacity(5.0), 1.0);
}

TEST(TransferFunction, ErrorsNameTheProblem) {
  EXPECT_NE(errorOf(R"({"color": [[5, 1, 1, 1], [1, 0, 0, 0]], "opacity": [[0, 0]]})").find("not sorted"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"color": [[0, 1, 2, 1]], "opacity": [[0, 0]]})").find("outside [0, 1]"), std::string::npos);
  EXPECT_NE(errorOf(R"({"color": [[0, 1, 1, 1]], "opacity": [[0, -0.1]]})").find("outside [0, 1]"), std::string::npos);
  EXPECT_NE(errorOf(R"({"color": [[0, 1, 1, 1]], "opacity": [[0, 0.5]], "colour": []})").find("unknown key 'colour'"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"color": [], "opacity": [[0, 0.5]]})").find("at least one"), std::string::npos);
  EXPECT_NE(errorOf(R"({"color": [[0, 1, 1]], "opacity": [[0, 0.5]]})").find("array of 4"), std::string::npos);
  EXPECT_NE(errorOf(R"({"color": [[0, 1, 1, 1]], "opacity": [[0, 0.5]], "unit_distance": 0})").find("unit_distance"),
            std::string::npos);
  EXPECT_EQ(errorOf(R"({"color": [[0, 1, 1, 1]], "opacity": [[0, 0.5]]})"), "");
}

TEST(SampleTable, MatchesExactEvaluationAndKnowsEmptyRanges) {
  const auto tf =
      parse(R"({"color": [[0, 0, 0, 1], [100, 1, 0, 0]], "opacity": [[0, 0], [40, 0], [60, 0.5], [100, 0.5]]})");
  const auto table = buildSampleTable(tf, 0.5, 1.0);
  for (double v = 0.0; v <= 100.0; v += 3.7) {
    const double alpha = tf.sampleAlpha(v, 0.5, 1.0);
    EXPECT_NEAR(table.lookup(static_cast<float>(v)).a, alpha, 2e-4) << v;
    EXPECT_NEAR(table.lookup(static_cast<float>(v)).r, tf.color(v).r * alpha, 2e-4) << v;
  }
  EXPECT_FALSE(table.anyVisible(0.0, 39.0));
  EXPECT_TRUE(table.anyVisible(30.0, 41.0));
  EXPECT_TRUE(table.anyVisible(70.0, 71.0));
}

}  // namespace
}  // namespace vl3
