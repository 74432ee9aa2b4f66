// The sample table a render reads, kept across frames with what was derived from it (the cells'
// classification, a device's copy): rebuilt only when the transfer function, the step, the unit
// distance or the ray mode change.
#pragma once
#include <functional>
#include <string>

#include "vl3/render/effects.hpp"
#include "vl3/timing.hpp"

namespace vl3 {

class FrameTables {
 public:
  // preIntegratedCells: the backend classifies a pre-integrated frame's cells by that table
  // (MacroCells::classifyPreIntegrated), so turning pre-integration on or off derives again.
  explicit FrameTables(bool preIntegratedCells = false) : preIntegratedCells_(preIntegratedCells) {}
  using Derive = std::function<void(const SampleTable&)>;
  // The table for this frame. Built again, and `derive` run on it (classify the cells, upload
  // it), only when the key (transferTableKey, and MIP's own table) differs from the last
  // frame's, or after forget(). Counts in `timer` tables_built (1 when it built, else 0) and
  // the seconds building and deriving took: table_first_seconds for the first table of a volume
  // (since newVolume()), table_change_seconds for any rebuild after it (an interactive session
  // renders many frames of one setting).
  const SampleTable& prepare(const TransferFunction& tf, double dt, double unitDistance, const Effects* effects,
                             StageTimer& timer, const Derive& derive);
  // What was derived is gone (new cells, a new device buffer): the next frame builds anew.
  void forget() { key_.clear(); }
  // A new volume: forget(), and its first table counts as the first.
  void newVolume() {
    forget();
    builtForVolume_ = false;
  }

 private:
  bool preIntegratedCells_ = false;
  std::string key_;  // empty: nothing built since forget()
  bool builtForVolume_ = false;
  SampleTable table_;
};

}  // namespace vl3
