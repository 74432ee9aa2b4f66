// The base of loaders whose data becomes a SparseField (OpenVDB, AMR, synthetic:sparse):
// load() and loadRegion() from one readField that may build only a rank's window.
#pragma once
#include <string>

#include "vl3/loader.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {

// Global points [lo, hi] of a field as a volume holding only the window they read (the
// field as it is when it is that window already): what a sparse loader's load and loadRegion
// return. `origin`: the global point of the field's own point 0 (a loader that built a window).
Volume sparseRegion(SparseField field, const Index3& lo, const Index3& hi, const Index3& origin = Index3(0));

// A loader whose data becomes a SparseField: load() reads it whole, loadRegion() only what
// samples in the region can read (a rank's share), both from readField.
class SparseLoader : public Loader {
 public:
  Volume load(const std::string& path, const LoadOptions& options) const final;
  Volume loadRegion(const std::string& path, const LoadOptions& options, const Index3& lo,
                    const Index3& hi) const final;

 protected:
  // The field, or with `bounds` (global points lo, hi) at least what samples there can read;
  // a loader that builds only a window of the lattice sets `origin` to its first global point.
  virtual SparseField readField(const std::string& path, const LoadOptions& options, const Index3* bounds,
                                Index3& origin) const = 0;
};

}  // namespace vl3
