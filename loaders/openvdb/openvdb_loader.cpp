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
  for (const auto& grid : grids) list += (list.empty() ? "" : ", ") + grid->getName() + " (" + gridKind(*grid) + ")";
  return list;
}

// --array/--grid NAME, or the first float or double grid; anything else refused with the list.
openvdb::GridBase::ConstPtr chooseGrid(const std::string& path, const openvdb::GridPtrVec& grids,
                                       const std::string& wanted) {
  for (const auto& grid : grids) {
    if (!wanted.empty() && grid->getName() != wanted) continue;
    if (isScalarGrid(*grid)) return grid;
    if (!wanted.empty())
      fail(path, "grid '" + wanted + "' is " + gridKind(*grid) +
                     ", not a scalar grid; vl3 renders float and double grids (scalar grids here: " +
                     scalarGridList(grids) + ")");
  }
  if (!wanted.empty()) fail(path, "no grid named '" + wanted + "' (grids: " + allGridList(grids) + ")");
  fail(path, "no scalar grid to render: vl3 renders float and double grids, and this file holds " + allGridList(grids) +
                 " (point and vector grids are not volumes)");
}

// The index box vl3 renders: the active voxels' box, its low corner moved down to a leaf
// origin so vl3 pages are the VDB leaves, and at least two points per axis.
struct IndexPlacement {
  openvdb::Coord lo;
  Index3 dims{2};
};

IndexPlacement placement(const std::string& path, const openvdb::GridBase& grid) {
  openvdb::Vec3i min, max;
  const auto bboxMin = grid.getMetadata<openvdb::Vec3IMetadata>(openvdb::GridBase::META_FILE_BBOX_MIN);
  const auto bboxMax = grid.getMetadata<openvdb::Vec3IMetadata>(openvdb::GridBase::META_FILE_BBOX_MAX);
  if (bboxMin && bboxMax) {
    min = bboxMin->value();
    max = bboxMax->value();
  } else {
    const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
    min = box.min().asVec3i();
    max = box.max().asVec3i();
  }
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
    const auto grid = chooseGrid(path, *grids, options.array);
    return VolumeInfo{gridGeometry(path, *grid, placement(path, *grid)), VoxelType::Float32};
  }

  // The grid is clipped to the leaves near [lo, hi] before it becomes a field, which keeps
  FileDescription describe(const std::string& path, const LoadOptions& options) const override {
    const auto grids = gridHeaders(path);
    FileDescription description;
    for (const auto& grid : *grids) {
      ArrayInfo info;
      info.name = grid->getName();
      info.type = gridKind(*grid);
      info.components = grid->isType<openvdb::Vec3SGrid>() || grid->isType<openvdb::Vec3DGrid>() ? 3 : 1;
      description.arrays.push_back(info);
    }
    const auto grid = chooseGrid(path, *grids, options.array);
    description.chosen = grid->getName();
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
    const auto header = chooseGrid(path, *headers, options.array);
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
      for (const auto& candidate : *stream.getGrids())
        if (candidate->getName() == header->getName()) grid = candidate;
      if (!grid) fail(path, "grid '" + header->getName() + "' listed in the header could not be read");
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
