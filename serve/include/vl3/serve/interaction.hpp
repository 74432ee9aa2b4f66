// When to render and at what quality: interactive frames while input keeps coming, one still
// once it has settled, and the image scale and step whose predicted time meets the frame budget.
#pragma once
#include <chrono>
#include <cstddef>
#include <deque>
#include <optional>

namespace vl3::serve {

using Clock = std::chrono::steady_clock;

enum class Quality { Interactive, Still };
const char* qualityName(Quality quality);

class InteractionState {
 public:
  explicit InteractionState(Clock::duration settle = std::chrono::milliseconds(150)) : settle_(settle) {}
  // A camera or scene change arrived at `now`.
  void input(Clock::time_point now);
  // A client needs a full-quality frame of the current view (it just joined, or resized).
  void owe(Clock::time_point now);
  // What to render at `now`: interactive frames while input arrives, one still when it has been
  // quiet for the settle time, nothing while nothing changed.
  std::optional<Quality> next(Clock::time_point now);
  // How long the loop may wait for input before next() has a still to give; nothing: until input.
  std::optional<Clock::duration> untilStill(Clock::time_point now) const;

 private:
  Clock::duration settle_;
  Clock::time_point lastInput_{};
  bool changed_ = false;
  bool stillOwed_ = false;
};

// An interactive frame's image scale (its sides over the view's) and step factor (its step over
// the scene's), with the render time predicted for them.
struct QualityChoice {
  double scale = 1.0;
  double stepFactor = 1.0;
  double predictedSeconds = 0.0;
};

// The render's cost as the model's frame-overhead terms put it, fitted online from this
// server's own frames: seconds = fixed + per pixel * pixels + per sample * samples.
class QualityChooser {
 public:
  explicit QualityChooser(double budgetSeconds, std::size_t window = 48) : budget_(budgetSeconds), window_(window) {}
  // Start from a calibration's terms (per lane already divided out); own frames refit them.
  void seed(double fixedSeconds, double secondsPerPixel, double secondsPerSample);
  // One rendered frame: its pixels, its samples and the seconds its render and composite took.
  void record(double pixels, double samples, double seconds);
  double predict(double pixels, double samples) const;
  // The largest scale, then the finest step, whose prediction meets the budget (the smallest
  // candidate when none does). `samplesPerPixel`: at full scale and the scene's step.
  QualityChoice choose(int width, int height, double samplesPerPixel) const;
  double budget() const { return budget_; }

 private:
  void refit();
  double budget_;
  std::size_t window_;
  struct Sample {
    double pixels, samples, seconds;
  };
  std::deque<Sample> history_;
  double fixed_ = 0, perPixel_ = 0, perSample_ = 0;
  bool fitted_ = false;
};

}  // namespace vl3::serve
