// Sparse loaders' shared half: a field read whole or as the window a region reads,
// returned as a volume that holds only that window.
#include "vl3/loaders/sparse_loader.hpp"

#include <memory>

namespace vl3 {

Volume sparseRegion(SparseField field, const Index3& lo, const Index3& hi, const Index3& origin) {
  const Index3 first = lo - origin, last = hi - origin;  // on the field's own lattice
  const Geometry own = field.geometry();
  const LatticeWindow window = latticeWindow(own.dims, first, last);
  const bool already = window.origin == Index3(0) && window.dims == own.dims;
  Index3 shift(0);
  auto kept = std::make_shared<SparseField>(already ? std::move(field) : field.restrictedTo(first, last, shift));
  return Volume(regionGeometry(own, first, last), std::move(kept), first - shift);
}

Volume SparseLoader::load(const std::string& path, const LoadOptions& options) const {
  Index3 origin(0);
  SparseField field = readField(path, options, nullptr, origin);
  const Index3 last = field.geometry().dims - Index3(1);
  return sparseRegion(std::move(field), origin, origin + last, origin);
}

Volume SparseLoader::loadRegion(const std::string& path, const LoadOptions& options, const Index3& lo,
                                const Index3& hi) const {
  const Index3 bounds[2] = {lo, hi};
  Index3 origin(0);
  SparseField field = readField(path, options, bounds, origin);
  return sparseRegion(std::move(field), lo, hi, origin);
}

}  // namespace vl3
