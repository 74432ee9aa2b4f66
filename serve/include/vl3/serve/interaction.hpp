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
  // The pace of the gesture under way: the median gap between its recent inputs (gaps of the
  // settle time or more start a new gesture); nothing until three gaps are known.
  std::optional<Clock::duration> inputInterval() const;

 private:
  static constexpr std::size_t kPaceWindow = 9;
  Clock::duration settle_;
  Clock::time_point lastInput_{};
  bool changed_ = false;
  bool stillOwed_ = false;
  std::deque<Clock::duration> gaps_;
};

// The render thread's time for one interactive frame: 80% of 1 / target-fps, and 80% of the
// input's pace when that is shorter (so a message finds the renderer idle rather than waiting
// for a frame that cannot show it), never below 80% of 1/60 s. The rest is slack for jitter.
double interactiveBudget(double targetFps, std::optional<Clock::duration> inputInterval);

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
  explicit QualityChooser(std::size_t window = 48) : window_(window) {}
  // Start from a calibration's terms (per lane already divided out); own frames refit them.
  void seed(double fixedSeconds, double secondsPerPixel, double secondsPerSample);
  // One frame: its pixels, its samples and the seconds the render thread spent on it (render,
  // composite, the copy to 8 bits and the encode).
  void record(double pixels, double samples, double seconds);
  double predict(double pixels, double samples) const;
  // The largest scale, then the finest step, whose prediction meets the budget (the smallest
  // candidate when none does). `samplesPerPixel`: at full scale and the scene's step.
  QualityChoice choose(int width, int height, double samplesPerPixel, double budgetSeconds) const;

 private:
  void refit();
  std::size_t window_;
  struct Sample {
    double pixels, samples, seconds;
  };
  std::deque<Sample> history_;
  double fixed_ = 0, perPixel_ = 0, perSample_ = 0;
  bool fitted_ = false;
};

}  // namespace vl3::serve
