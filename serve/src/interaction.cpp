// The interactive/still state machine and the model-driven choice of scale and step.
#include "vl3/serve/interaction.hpp"

#include <algorithm>
#include <array>
#include <vector>

#include "vl3/error.hpp"
#include "vl3/model/model_calibration.hpp"

namespace vl3::serve {

const char* qualityName(Quality quality) { return quality == Quality::Still ? "still" : "interactive"; }

void InteractionState::input(Clock::time_point now) {
  const Clock::duration gap = now - lastInput_;
  if (gap < settle_) {
    gaps_.push_back(gap);
    while (gaps_.size() > kPaceWindow) gaps_.pop_front();
  } else {
    gaps_.clear();
  }
  lastInput_ = now;
  changed_ = true;
}

std::optional<Clock::duration> InteractionState::inputInterval() const {
  if (gaps_.size() < 3) return std::nullopt;
  std::vector<Clock::duration> sorted(gaps_.begin(), gaps_.end());
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  return sorted[sorted.size() / 2];
}

double interactiveBudget(double targetFps, std::optional<Clock::duration> inputInterval) {
  constexpr double kShare = 0.8, kFastestPace = 1.0 / 60;
  double seconds = 1.0 / targetFps;
  if (inputInterval)
    seconds = std::min(seconds, std::max(kFastestPace, std::chrono::duration<double>(*inputInterval).count()));
  return kShare * seconds;
}

void InteractionState::owe(Clock::time_point now) {
  stillOwed_ = true;
  if (!changed_) lastInput_ = std::min(lastInput_, now - settle_);
}

std::optional<Quality> InteractionState::next(Clock::time_point now) {
  const bool settled = now - lastInput_ >= settle_;
  if (changed_ && !settled) {
    changed_ = false;
    stillOwed_ = true;
    return Quality::Interactive;
  }
  if ((changed_ || stillOwed_) && settled) {
    changed_ = stillOwed_ = false;
    return Quality::Still;
  }
  return std::nullopt;
}

std::optional<Clock::duration> InteractionState::untilStill(Clock::time_point now) const {
  if (!stillOwed_ && !changed_) return std::nullopt;
  return std::max(Clock::duration::zero(), lastInput_ + settle_ - now);
}

void QualityChooser::seed(double fixedSeconds, double secondsPerPixel, double secondsPerSample) {
  fixed_ = std::max(0.0, fixedSeconds);
  perPixel_ = std::max(0.0, secondsPerPixel);
  perSample_ = std::max(0.0, secondsPerSample);
  fitted_ = perSample_ > 0;
}

void QualityChooser::record(double pixels, double samples, double seconds) {
  if (!(pixels > 0) || !(seconds > 0)) return;
  history_.push_back({pixels, samples, seconds});
  while (history_.size() > window_) history_.pop_front();
  refit();
}

// Least squares on relative residuals (the model's own fit) when the frames vary enough to
// separate the terms and every term comes out positive; else seconds in proportion to samples.
void QualityChooser::refit() {
  std::vector<std::vector<double>> x;
  std::vector<double> y;
  for (const auto& s : history_) {
    x.push_back({1.0, s.pixels, s.samples});
    y.push_back(s.seconds);
  }
  if (history_.size() >= 6) {
    try {
      const auto fit = model::fitLeastSquares(x, y);
      const auto& c = fit.coefficients;
      if (c.size() == 3 && c[0] >= 0 && c[1] >= 0 && c[2] > 0) {
        fixed_ = c[0], perPixel_ = c[1], perSample_ = c[2];
        fitted_ = true;
        return;
      }
    } catch (const Error&) {
      // Frames all of one size and step cannot separate the terms: the proportional rule below.
    }
  }
  std::vector<double> ratios;
  for (const auto& s : history_)
    if (s.samples > 0) ratios.push_back(s.seconds / s.samples);
  if (ratios.empty()) return;
  std::nth_element(ratios.begin(), ratios.begin() + static_cast<std::ptrdiff_t>(ratios.size() / 2), ratios.end());
  fixed_ = perPixel_ = 0;
  perSample_ = ratios[ratios.size() / 2];
  fitted_ = true;
}

double QualityChooser::predict(double pixels, double samples) const {
  return fixed_ + perPixel_ * pixels + perSample_ * samples;
}

QualityChoice QualityChooser::choose(int width, int height, double samplesPerPixel, double budgetSeconds) const {
  // Fewer pixels first (they are scaled up smoothly), then a coarser step.
  static constexpr std::array<std::array<double, 2>, 9> kLadder{{{1.0, 1.0},
                                                                 {0.75, 1.0},
                                                                 {0.5, 1.0},
                                                                 {0.5, 2.0},
                                                                 {0.375, 2.0},
                                                                 {0.25, 2.0},
                                                                 {0.25, 4.0},
                                                                 {0.125, 4.0},
                                                                 {0.125, 8.0}}};
  const double fullPixels = static_cast<double>(width) * height;
  QualityChoice choice;
  for (const auto& [scale, stepFactor] : kLadder) {
    const double pixels = fullPixels * scale * scale;
    choice = {scale, stepFactor, predict(pixels, samplesPerPixel * pixels / stepFactor)};
    if (!fitted_ || choice.predictedSeconds <= budgetSeconds) return choice;
  }
  return choice;
}

}  // namespace vl3::serve
