// Per-stage timings with the paper's stage names (docs/timing.md), plus counters,
// recorded per frame and written as one JSON object per line.
#pragma once
#include <array>
#include <chrono>
#include <map>
#include <nlohmann/json_fwd.hpp>  // the full header costs 2 s in every file; users include it
#include <string>
#include <string_view>
#include <vector>

namespace vl3 {

namespace stage {
inline constexpr std::string_view load = "load";
inline constexpr std::string_view partition = "partition";
inline constexpr std::string_view upload = "upload";      // T_LoadGPU
inline constexpr std::string_view render = "render";      // T_GPURender
inline constexpr std::string_view readback = "readback";  // T_ReadBackGPU
inline constexpr std::string_view network = "network";    // T_NetworkTransfer
inline constexpr std::string_view compositeUpload = "composite-upload";
inline constexpr std::string_view blend = "blend";  // T_BlendImages x iterations
inline constexpr std::string_view compositeReadback = "composite-readback";
inline constexpr std::string_view encode = "encode";  // T_Encode: each rank's share to 8 bits, compressed
inline constexpr std::string_view stream = "stream";  // T_Stream: the compressed pieces gathered to rank 0
inline constexpr std::string_view write = "write";
}  // namespace stage

inline constexpr std::array<std::string_view, 12> kStageNames = {stage::load,
                                                                 stage::partition,
                                                                 stage::upload,
                                                                 stage::render,
                                                                 stage::readback,
                                                                 stage::network,
                                                                 stage::compositeUpload,
                                                                 stage::blend,
                                                                 stage::compositeReadback,
                                                                 stage::encode,
                                                                 stage::stream,
                                                                 stage::write};

// Accumulates seconds per stage and counts per counter name for one frame.
class StageTimer {
 public:
  class Scope {
   public:
    Scope(StageTimer& timer, std::string_view stage);
    ~Scope();
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    StageTimer& timer_;
    std::string_view stage_;
    std::chrono::steady_clock::time_point start_;
  };

  // Times the enclosing scope into `stage`, which must be one of kStageNames.
  [[nodiscard]] Scope measure(std::string_view stage) { return Scope(*this, stage); }
  void add(std::string_view stage, double seconds);
  void count(std::string_view counter, double amount);
  void merge(const StageTimer& other);

  double seconds(std::string_view stage) const;
  double counter(std::string_view name) const;
  const std::map<std::string, double, std::less<>>& counters() const { return counters_; }
  double total() const;
  // {"load": s, ...} with every stage present (0 when it did not run).
  nlohmann::json stagesJson() const;

 private:
  std::map<std::string, double, std::less<>> stages_;
  std::map<std::string, double, std::less<>> counters_;
};

// The median: the middle value, or the mean of the two middle ones for an even count
// (0 for none). Every median vl3 reports (frames, rounds, fits' residuals) is this one.
double medianOf(std::vector<double> values);

}  // namespace vl3
