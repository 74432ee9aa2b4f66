// AMR hierarchies to sparse fields: each level's boxes become bricks on that level's lattice of
// cell centres, placed on the finest one, with NaN where a level has no data (docs/sparse.md).
#include "vl3/loaders/amr.hpp"

#include <algorithm>
#include <limits>
#include <sstream>

#include "vl3/error.hpp"

namespace vl3 {
namespace {

std::string boxText(const Index3& lo, const Index3& hi) {
  std::ostringstream text;
  text << "(" << lo.x << "," << lo.y << "," << lo.z << ")-(" << hi.x << "," << hi.y << "," << hi.z << ")";
  return text.str();
}

void checkLevels(const AmrHierarchy& hierarchy) {
  if (hierarchy.levels.empty()) fail(hierarchy.where, "the AMR hierarchy has no levels");
  for (int a = 0; a < 3; ++a)
    if (hierarchy.coarseCells[a] < 1 || !(hierarchy.coarseCellSize[a] > 0.0))
      fail(hierarchy.where, "the coarsest level's domain is empty or its cell size is not positive");
  for (std::size_t l = 0; l < hierarchy.levels.size(); ++l) {
    const Index3 ratio = hierarchy.levels[l].ratio;
    if (glm::any(glm::lessThan(ratio, Index3(1))) || glm::any(glm::greaterThan(ratio, Index3(64))))
      fail(hierarchy.where, "level " + std::to_string(l) + " has a refinement ratio outside 1 to 64");
  }
  checkedVoxelCount(hierarchy.domainCells(hierarchy.levels.size() - 1), hierarchy.where + ": the finest level");
}

// The boxes of one level touching each page's points, so a point's value is found among a few.
struct PageBoxes {
  Index3 dims, pages;
  std::vector<std::vector<const AmrBox*>> lists;

  PageBoxes(const AmrLevel& level, const Index3& levelDims, const std::string& where, std::size_t index)
      : dims(levelDims) {
    for (int a = 0; a < 3; ++a) pages[a] = std::max<std::int64_t>(1, (dims[a] - 1 + kPageCells - 1) / kPageCells);
    lists.resize(static_cast<std::size_t>(pages.x * pages.y * pages.z));
    for (const AmrBox& box : level.boxes) {
      const std::string name = "level " + std::to_string(index) + " box " + boxText(box.lo, box.hi);
      if (glm::any(glm::lessThan(box.lo, Index3(0))) || glm::any(glm::greaterThanEqual(box.hi, dims)) ||
          glm::any(glm::lessThan(box.hi, box.lo)))
        fail(where, name + " lies outside the level's domain of " + std::to_string(dims.x) + "x" +
                        std::to_string(dims.y) + "x" + std::to_string(dims.z) + " cells");
      const Index3 cells = box.cells();
      if (static_cast<std::int64_t>(box.values.size()) != cells.x * cells.y * cells.z)
        fail(where, name + " holds " + std::to_string(box.values.size()) + " values for " +
                        std::to_string(cells.x * cells.y * cells.z) + " cells");
      const Index3 first = pageOf(box.lo), last = pageOf(box.hi);
      for (std::int64_t z = first.z; z <= last.z; ++z)
        for (std::int64_t y = first.y; y <= last.y; ++y)
          for (std::int64_t x = first.x; x <= last.x; ++x) lists[index1(Index3(x, y, z))].push_back(&box);
    }
  }
  Index3 pageOf(const Index3& point) const { return glm::min(point / Index3(kPageCells), pages - Index3(1)); }
  std::size_t index1(const Index3& page) const {
    return static_cast<std::size_t>(page.x + pages.x * (page.y + pages.y * page.z));
  }
  // The last box listed that covers the point wins, so later boxes overwrite earlier ones.
  float value(const Index3& point) const {
    const auto& list = lists[index1(pageOf(point))];
    for (auto box = list.rbegin(); box != list.rend(); ++box) {
      const AmrBox& b = **box;
      if (glm::all(glm::greaterThanEqual(point, b.lo)) && glm::all(glm::lessThanEqual(point, b.hi))) {
        const Index3 local = point - b.lo, cells = b.cells();
        return b.values[static_cast<std::size_t>(local.x + cells.x * (local.y + cells.y * local.z))];
      }
    }
    return std::numeric_limits<float>::quiet_NaN();
  }
};

}  // namespace

Index3 AmrHierarchy::refinementBelow(std::size_t level) const {
  Index3 factor(1);
  for (std::size_t l = level + 1; l < levels.size(); ++l) factor *= levels[l].ratio;
  return factor;
}

Index3 AmrHierarchy::domainCells(std::size_t level) const {
  Index3 cells = coarseCells;
  for (std::size_t l = 1; l <= level && l < levels.size(); ++l) cells *= levels[l].ratio;
  return cells;
}

Geometry amrGeometry(const AmrHierarchy& hierarchy) {
  checkLevels(hierarchy);
  const std::size_t finest = hierarchy.levels.size() - 1;
  Geometry geometry;
  geometry.dims = hierarchy.domainCells(finest);
  const glm::dvec3 size = hierarchy.coarseCellSize / glm::dvec3(hierarchy.refinementBelow(0));
  geometry.spacing = size;
  geometry.origin = hierarchy.domainLo + 0.5 * size;
  for (int a = 0; a < 3; ++a)
    if (geometry.dims[a] < 2)
      fail(hierarchy.where, std::string("the finest level has one cell on axis ") + "xyz"[a] +
                                "; vl3 renders AMR domains two or more cells wide");
  return geometry;
}

SparseField amrField(const AmrHierarchy& hierarchy) {
  SparseField field(amrGeometry(hierarchy));
  for (std::size_t l = 0; l < hierarchy.levels.size(); ++l) {
    LevelSource source;
    // A level one cell wide on an axis is stretched to two points holding the same cell.
    const Index3 cells = hierarchy.domainCells(l);
    source.dims = glm::max(cells, Index3(2));
    const PageBoxes boxes(hierarchy.levels[l], cells, hierarchy.where, l);
    // Level cell c is centred at global index (c + 0.5) R - 0.5, so q = (g + 0.5) / R - 0.5.
    const glm::dvec3 ratio(hierarchy.refinementBelow(l));
    source.scale = 1.0 / ratio;
    source.offset = 0.5 / ratio - 0.5;
    // PageBoxes pages its cells as addLevel pages the (same or stretched) lattice.
    source.explicitPage = [&](const Index3& page) { return !boxes.lists[boxes.index1(page)].empty(); };
    source.constant = [](const Index3&) { return std::numeric_limits<float>::quiet_NaN(); };
    source.value = [&](const Index3& point) { return boxes.value(glm::min(point, cells - Index3(1))); };
    field.addLevel(source);
  }
  return field;
}

bool amrBoxReaches(const AmrHierarchy& hierarchy, std::size_t level, const Index3& boxLo, const Index3& boxHi,
                   const Index3& lo, const Index3& hi) {
  const glm::dvec3 ratio(hierarchy.refinementBelow(level));
  for (int a = 0; a < 3; ++a) {
    // The box's cell centres in global indices, widened by the stencil: a level cell and a point.
    const double first = (static_cast<double>(boxLo[a]) + 0.5) * ratio[a] - 0.5 - ratio[a] - 1.0;
    const double last = (static_cast<double>(boxHi[a]) + 0.5) * ratio[a] - 0.5 + ratio[a] + 1.0;
    if (last < static_cast<double>(lo[a]) || first > static_cast<double>(hi[a])) return false;
  }
  return true;
}

std::vector<std::string> describeAmr(const AmrHierarchy& hierarchy) {
  std::vector<std::string> lines;
  for (std::size_t l = 0; l < hierarchy.levels.size(); ++l) {
    const Index3 cells = hierarchy.domainCells(l);
    std::int64_t boxCells = 0;
    for (const AmrBox& box : hierarchy.levels[l].boxes) boxCells += box.cells().x * box.cells().y * box.cells().z;
    const double cover = 100.0 * static_cast<double>(boxCells) / static_cast<double>(cells.x * cells.y * cells.z);
    std::ostringstream line;
    line.precision(3);
    line << "AMR level " << l << ": " << hierarchy.levels[l].boxes.size() << " boxes, " << boxCells << " cells ("
         << cover << "% of its " << cells.x << "x" << cells.y << "x" << cells.z << " domain)";
    if (l > 0) {
      const Index3 r = hierarchy.levels[l].ratio;
      line << ", ratio " << r.x;
      if (r.y != r.x || r.z != r.x) line << "x" << r.y << "x" << r.z;
    }
    lines.push_back(line.str());
  }
  lines.push_back("AMR sampling: the finest level whose eight surrounding cell centres hold data (docs/sparse.md)");
  return lines;
}

}  // namespace vl3
