// Loader 'openvdb': float and double grids of .vdb files, read with Debian's OpenVDB and kept
// sparse: VDB leaves become vl3 bricks, tiles and background stay constant pages.
#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetUtil.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <utility>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/loaders/sparse_loader.hpp"
#include "vl3/registry.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3 {
namespace {

void initialiseOpenvdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

bool isScalarGrid(const openvdb::GridBase& grid) {
  return grid.isType<openvdb::FloatGrid>() || grid.isType<openvdb::DoubleGrid>();
}

std::string gridKind(const openvdb::GridBase& grid) {
  std::string kind = grid.valueType();
  const auto gridClass = grid.getGridClass();
  if (gridClass != openvdb::GRID_UNKNOWN) kind += ", " + openvdb::GridBase::gridClassToString(gridClass);
  return kind;
}

// The file's grids with their metadata and transforms (no voxels), errors named by path.
openvdb::GridPtrVecPtr gridHeaders(const std::string& path) {
  initialiseOpenvdb();
  try {
    openvdb::io::File file(path);
    file.open(false);
    auto grids = file.readAllGridMetadata();
    file.close();
    if (!grids || grids->empty()) fail(path, "the OpenVDB file holds no grids");
    return grids;
  } catch (const openvdb::Exception& e) {
    fail(path, std::string("OpenVDB could not read the file: ") + e.what());
  }
}

std::string scalarGridList(const openvdb::GridPtrVec& grids) {
  std::string list;
  for (const auto& grid : grids)
    if (isScalarGrid(*grid)) list += (list.empty() ? "" : ", ") + grid->getName();
  return list.empty() ? "none" : list;
}

std::string allGridList(const openvdb::GridPtrVec& grids) {
  std::string list;
  for (std::size_t i = 0; i < grids.size(); ++i)
    list +=
        (list.empty() ? "#" : ", #") + std::to_string(i) + " " + grids[i]->getName() + " (" + gridKind(*grids[i]) + ")";
  return list;
}

// `--grid #N` (or a bare number no grid is named) counts grids from 0 in file order, as
// `vl3 info` numbers them; nothing when `wanted` is a name.
std::optional<std::size_t> gridIndexIn(const openvdb::GridPtrVec& grids, const std::string& wanted) {
  const std::string digits = wanted.starts_with('#') ? wanted.substr(1) : wanted;
  if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos)
    return std::nullopt;
  if (!wanted.starts_with('#'))
    for (const auto& grid : grids)
      if (grid->getName() == wanted) return std::nullopt;  // a grid of that name comes first
  return static_cast<std::size_t>(std::stoul(digits));
}

// --array/--grid NAME or #N, or the first float or double grid; anything else refused with
// the list. Returns the grid's place in the file: names may repeat (Houdini writes three
// grids named `density`), so the place, not the name, says which grid to read.
std::size_t chooseGrid(const std::string& path, const openvdb::GridPtrVec& grids, const std::string& wanted) {
  auto scalarOrRefused = [&](std::size_t i) {
    if (isScalarGrid(*grids[i])) return i;
    fail(path, "grid #" + std::to_string(i) + " '" + grids[i]->getName() + "' is " + gridKind(*grids[i]) +
                   ", not a scalar grid; vl3 renders float and double grids (scalar grids here: " +
                   scalarGridList(grids) + ")");
  };
  if (const auto index = gridIndexIn(grids, wanted)) {
    if (*index >= grids.size())
      fail(path, "--grid " + wanted + ": the file holds " + std::to_string(grids.size()) + " grids, #0 to #" +
                     std::to_string(grids.size() - 1) + " (grids: " + allGridList(grids) + ")");
    return scalarOrRefused(*index);
  }
  for (std::size_t i = 0; i < grids.size(); ++i) {
    if (!wanted.empty() && grids[i]->getName() == wanted) return scalarOrRefused(i);
    if (wanted.empty() && isScalarGrid(*grids[i])) return i;
  }
  if (!wanted.empty()) fail(path, "no grid named '" + wanted + "' (grids: " + allGridList(grids) + ")");
  fail(path, "no scalar grid to render: vl3 renders float and double grids, and this file holds " + allGridList(grids) +
                 " (point and vector grids are not volumes)");
}

// The active voxels' index box (inclusive): the file's metadata, or the tree's when the metadata
// lacks it; max < min on some axis when no voxel is active.
std::pair<openvdb::Vec3i, openvdb::Vec3i> activeIndexBox(const openvdb::GridBase& grid) {
  const auto lo = grid.getMetadata<openvdb::Vec3IMetadata>(openvdb::GridBase::META_FILE_BBOX_MIN);
  const auto hi = grid.getMetadata<openvdb::Vec3IMetadata>(openvdb::GridBase::META_FILE_BBOX_MAX);
  if (lo && hi) return {lo->value(), hi->value()};
  const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
  return {box.min().asVec3i(), box.max().asVec3i()};
}

// The active voxels the file's metadata counts (as vdb_print prints them), or the tree's when
// the metadata lacks it.
std::int64_t activeVoxelCount(const openvdb::GridBase& grid) {
  if (const auto count = grid.getMetadata<openvdb::Int64Metadata>(openvdb::GridBase::META_FILE_VOXEL_COUNT))
    return count->value();
  return static_cast<std::int64_t>(grid.activeVoxelCount());
}

// What `vl3 info` prints under a grid: its class, active voxels, and index and world boxes.
std::vector<std::string> gridDetails(const openvdb::GridBase& grid) {
  const auto [a, b] = activeIndexBox(grid);
  std::ostringstream counts;
  counts << "class " << openvdb::GridBase::gridClassToString(grid.getGridClass()) << ", value type " << grid.valueType()
         << ", " << activeVoxelCount(grid) << " active voxels";
  std::vector<std::string> lines{counts.str()};
  if (b[0] < a[0] || b[1] < a[1] || b[2] < a[2]) {
    lines.push_back("no active voxels: no bounding box");
    return lines;
  }
  std::ostringstream index, world;
  index << "index box (" << a[0] << ", " << a[1] << ", " << a[2] << ") .. (" << b[0] << ", " << b[1] << ", " << b[2]
        << ")";
  // The world box of the corner voxels' centres, over all eight corners (any linear transform).
  openvdb::Vec3d wlo(std::numeric_limits<double>::max()), whi(-std::numeric_limits<double>::max());
  for (int corner = 0; corner < 8; ++corner) {
    const openvdb::Vec3d p = grid.transform().indexToWorld(
        openvdb::Vec3d(corner & 1 ? b[0] : a[0], corner & 2 ? b[1] : a[1], corner & 4 ? b[2] : a[2]));
    wlo = openvdb::math::minComponent(wlo, p);
    whi = openvdb::math::maxComponent(whi, p);
  }
  world << "world box (" << wlo[0] << ", " << wlo[1] << ", " << wlo[2] << ") .. (" << whi[0] << ", " << whi[1] << ", "
        << whi[2] << ")";
  lines.push_back(index.str());
  lines.push_back(world.str());
  return lines;
}

// The index box vl3 renders: the active voxels' box, its low corner moved down to a leaf
// origin so vl3 pages are the VDB leaves, and at least two points per axis.
struct IndexPlacement {
  openvdb::Coord lo;
  Index3 dims{2};
};

IndexPlacement placement(const std::string& path, const openvdb::GridBase& grid) {
  const auto [min, max] = activeIndexBox(grid);
  IndexPlacement place;
  for (int a = 0; a < 3; ++a) {
    if (max[a] < min[a]) fail(path, "grid '" + grid.getName() + "' has no active voxels");
    place.lo[a] = (min[a] >> 3) << 3;  // floor to a multiple of 8, negative indices too
    place.dims[a] = std::max<std::int64_t>(2, std::int64_t{max[a]} - place.lo[a] + 1);
  }
  return place;
}

// World placement from the grid's transform; rotated, sheared or non-linear ones refused.
Geometry gridGeometry(const std::string& path, const openvdb::GridBase& grid, const IndexPlacement& place) {
  const openvdb::math::Transform& transform = grid.transform();
  const auto map = transform.baseMap();
  if (!map->isLinear())
    fail(path, "grid '" + grid.getName() + "' has a " + map->type() + " transform; vl3 renders axis-aligned grids");
  const openvdb::Mat4d matrix = map->getAffineMap()->getMat4();
  Geometry geometry;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if (r != c && matrix(r, c) != 0.0)
        fail(path, "grid '" + grid.getName() + "' is rotated or sheared by its transform; vl3 renders axis-aligned " +
                       "grids");
  const openvdb::Vec3d size = transform.voxelSize();
  const openvdb::Vec3d origin = transform.indexToWorld(place.lo);
  for (int a = 0; a < 3; ++a) {
    if (!(matrix(a, a) > 0.0))
      fail(path, "grid '" + grid.getName() + "' has a mirrored or zero voxel size on axis " + "xyz"[a]);
    geometry.spacing[a] = size[a];
    geometry.origin[a] = origin[a];
  }
  geometry.dims = place.dims;
  return geometry;
}

// The window of the sparse field of a loaded grid: a page is explicit where the tree has a
// leaf there.
template <class GridType>
SparseField buildField(const GridType& grid, const Geometry& geometry, const IndexPlacement& place,
                       const LatticeWindow& window) {
  // The background is the constant of the pages without leaves.
  SparseField field(windowGeometry(geometry, window));
  const auto& tree = grid.tree();
  typename GridType::ConstAccessor accessor = grid.getConstAccessor();
  auto coord = [&](const Index3& point) {
    return place.lo + openvdb::Coord(static_cast<openvdb::Int32>(point.x), static_cast<openvdb::Int32>(point.y),
                                     static_cast<openvdb::Int32>(point.z));
  };
  LevelSource source;
  source.dims = geometry.dims;
  source.explicitPage = [&](const Index3& page) { return tree.probeConstLeaf(coord(page * Index3(kPageCells))); };
  source.constant = [&](const Index3& page) {
    return static_cast<float>(accessor.getValue(coord(page * Index3(kPageCells))));
  };
  source.value = [&](const Index3& point) { return static_cast<float>(accessor.getValue(coord(point))); };
  field.addLevel(windowOf(source, window));
  return field;
}

class OpenvdbLoader final : public SparseLoader {
 public:
  std::string name() const override { return "openvdb"; }
  std::vector<std::string> extensions() const override { return {".vdb"}; }
  bool sniff(std::span<const std::byte> head) const override {
    static constexpr unsigned char magic[4] = {0x20, 0x42, 0x44, 0x56};  // 0x56444220, little-endian
    return head.size() >= 4 && std::memcmp(head.data(), magic, 4) == 0;
  }

  std::optional<VolumeInfo> probe(const std::string& path, const LoadOptions& options) const override {
    const auto grids = gridHeaders(path);
    const auto& grid = (*grids)[chooseGrid(path, *grids, options.array)];
    return VolumeInfo{gridGeometry(path, *grid, placement(path, *grid)), VoxelType::Float32};
  }

  // Every grid numbered, with its class, counts and boxes; the one read marked by its place.
  FileDescription describe(const std::string& path, const LoadOptions& options) const override {
    const auto grids = gridHeaders(path);
    FileDescription description;
    for (const auto& grid : *grids) {
      ArrayInfo info;
      info.name = grid->getName();
      info.type = gridKind(*grid);
      info.components = grid->isType<openvdb::Vec3SGrid>() || grid->isType<openvdb::Vec3DGrid>() ? 3 : 1;
      info.details = gridDetails(*grid);
      description.arrays.push_back(info);
    }
    const std::size_t chosen = chooseGrid(path, *grids, options.array);
    const auto& grid = (*grids)[chosen];
    description.chosen = grid->getName();
    description.chosenIndex = static_cast<int>(chosen);
    description.activeVoxels = activeVoxelCount(*grid);
    const auto sameName = std::count_if(grids->begin(), grids->end(),
                                        [&](const auto& other) { return other->getName() == grid->getName(); });
    if (sameName > 1)
      description.notes.push_back(std::to_string(sameName) + " grids are named '" + grid->getName() + "': #" +
                                  std::to_string(chosen) + " is read; choose another with --grid '#N'");
    const IndexPlacement place = placement(path, *grid);
    std::ostringstream note;
    note << "sparse: vl3 voxel (0,0,0) is VDB index (" << place.lo.x() << ", " << place.lo.y() << ", " << place.lo.z()
         << "), the leaf corner below the active box; leaves become bricks, tiles stay constant";
    description.notes.push_back(note.str());
    if (grid->getGridClass() == openvdb::GRID_LEVEL_SET)
      description.notes.push_back(
          "level set converted to a fog volume (openvdb::tools::sdfToFogVolume): 0 outside, rising to 1 across the "
          "narrow band, 1 inside");
    if (grid->saveFloatAsHalf()) description.notes.push_back("stored as half floats in the file, read as float32");
    return description;
  }

 protected:
  // The chosen grid as a sparse field; `bounds` (global points lo, hi), when given, clips
  // the grid to the leaves near them and the field to the window they read.
  SparseField readField(const std::string& path, const LoadOptions& options, const Index3* bounds,
                        Index3& origin) const override {
    const auto headers = gridHeaders(path);
    const std::size_t chosen = chooseGrid(path, *headers, options.array);
    const auto& header = (*headers)[chosen];
    const IndexPlacement place = placement(path, *header);
    const Geometry geometry = gridGeometry(path, *header, place);
    openvdb::GridBase::Ptr grid;
    std::error_code ignored;
    countBytesRead(static_cast<std::int64_t>(std::filesystem::file_size(path, ignored)));  // OpenVDB reads it
    try {
      // A stream we own, so a file cut short shows as a failed stream (OpenVDB's own File
      // reader fills missing leaves silently).
      std::ifstream in(path, std::ios::binary);
      openvdb::io::Stream stream(in, false);
      if (in.fail()) fail(path, "the file ends before its grids do (truncated?)");
      const auto grids = stream.getGrids();
      if (grids && chosen < grids->size()) grid = (*grids)[chosen];  // the same file order as the headers
      if (!grid || grid->getName() != header->getName())
        fail(path,
             "grid #" + std::to_string(chosen) + " '" + header->getName() + "' listed in the header could not be read");
    } catch (const openvdb::Exception& e) {
      fail(path, "OpenVDB could not read grid '" + header->getName() + "': " + e.what());
    }
    if (bounds) {
      // A page's brick reads up to a page beyond it: keep two pages of margin.
      const auto margin = static_cast<double>(2 * kPageCells);
      auto world = [&](const Index3& point, double shift) {
        const glm::dvec3 index = glm::dvec3(point) + shift;
        return header->transform().indexToWorld(place.lo.asVec3d() + openvdb::Vec3d(index.x, index.y, index.z));
      };
      grid->clipGrid(openvdb::BBoxd(world(bounds[0], -margin), world(bounds[1], margin)));
    }
    const LatticeWindow window = bounds ? latticeWindow(geometry.dims, bounds[0], bounds[1]) : wholeLattice(geometry);
    origin = window.origin;
    const bool levelSet = grid->getGridClass() == openvdb::GRID_LEVEL_SET;
    if (auto floats = openvdb::gridPtrCast<openvdb::FloatGrid>(grid)) {
      if (levelSet) openvdb::tools::sdfToFogVolume(*floats);
      return buildField(*floats, geometry, place, window);
    }
    auto doubles = openvdb::gridPtrCast<openvdb::DoubleGrid>(grid);
    if (levelSet) openvdb::tools::sdfToFogVolume(*doubles);
    return buildField(*doubles, geometry, place, window);
  }
};

}  // namespace

void registerOpenvdbLoader(LoaderRegistry& registry) {
  registry.addType<OpenvdbLoader>("openvdb", 0,
                                  "OpenVDB (.vdb) float/double grids, kept sparse: leaves as bricks, tiles constant; "
                                  "level sets as fog");
}

}  // namespace vl3
