// AMR hierarchies as loaders read them (levels of cell-centred boxes with refinement ratios)
// and the sparse field rays sample them through: the finest level that covers a point.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "vl3/sparse_field.hpp"

namespace vl3 {

// Cells [lo, hi] (inclusive, in its level's indices from the domain's low corner) and their
// values, x fastest; a NaN value is no data there, so samples fall back to a coarser level.
struct AmrBox {
  Index3 lo{0}, hi{0};
  std::vector<float> values;
  Index3 cells() const { return hi - lo + Index3(1); }
};

struct AmrLevel {
  Index3 ratio{1};  // refinement from the next coarser level (1 on level 0)
  std::vector<AmrBox> boxes;
};

struct AmrHierarchy {
  glm::dvec3 domainLo{0.0};  // world position of the domain's low corner
  glm::dvec3 coarseCellSize{1.0};
  Index3 coarseCells{1};  // the level-0 domain, in cells
  std::vector<AmrLevel> levels;
  std::string where;  // the file, for messages

  // Cells of the finest level per cell of `level`.
  Index3 refinementBelow(std::size_t level) const;
  Index3 domainCells(std::size_t level) const;
};

// The lattice rays sample: the finest level's cell centres over the whole domain.
Geometry amrGeometry(const AmrHierarchy& hierarchy);

// The hierarchy as a sparse field on amrGeometry: one field level per AMR level, bricks where
// boxes are (NaN at cells no box covers), NaN pages elsewhere. A sample takes the finest level
// whose eight surrounding cell centres all hold data. Boxes are checked against their level.
SparseField amrField(const AmrHierarchy& hierarchy);

// Whether samples among global points [lo, hi] can read cells [boxLo, boxHi] of `level`:
// region loaders read only the boxes that pass.
bool amrBoxReaches(const AmrHierarchy& hierarchy, std::size_t level, const Index3& boxLo, const Index3& boxHi,
                   const Index3& lo, const Index3& hi);

// What `vl3 info` says of a hierarchy: levels, boxes and cells per level.
std::vector<std::string> describeAmr(const AmrHierarchy& hierarchy);

}  // namespace vl3
