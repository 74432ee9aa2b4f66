// FrameTables: the sample table and what is derived from it, rebuilt when their inputs change.
#include "vl3/render/frame_tables.hpp"

#include <chrono>

namespace vl3 {

const SampleTable& FrameTables::prepare(const TransferFunction& tf, double dt, double unitDistance,
                                        const Effects* effects, StageTimer& timer, const Derive& derive) {
  const bool mip = effects && effects->mode == RayMode::MaximumIntensity;
  const bool preIntegrated = preIntegratedCells_ && effects && effects->preIntegrated;
  const std::string key =
      (mip ? "mip " : "") + std::string(preIntegrated ? "preint " : "") + transferTableKey(tf, dt, unitDistance);
  if (key == key_) {
    timer.count("tables_built", 0.0);
    return table_;
  }
  const auto start = std::chrono::steady_clock::now();
  table_ = sampleTableFor(tf, dt, unitDistance, effects);
  derive(table_);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  timer.count(builtForVolume_ ? "table_change_seconds" : "table_first_seconds", seconds);
  timer.count("tables_built", 1.0);
  builtForVolume_ = true;
  key_ = key;
  return table_;
}

}  // namespace vl3
