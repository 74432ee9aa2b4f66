// Loader 'vthb': VTK overlapping AMR (.vthb, version 1.1): levels of amr_box blocks, each a
// .vti piece read by the vti loader, assembled into an AMR hierarchy kept sparse.
#include <cmath>
#include <map>
#include <memory>
#include <sstream>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/loaders/amr.hpp"
#include "vl3/loaders/sparse_loader.hpp"
#include "vl3/loaders/xml_elements.hpp"
#include "vl3/registry.hpp"
#include "vti_file.hpp"

namespace vl3 {
namespace {

struct Piece {
  Index3 lo, hi;  // amr_box, in the level's indices from the dataset's origin
  std::string file;
};

struct VthbLevel {
  glm::dvec3 spacing{0.0};
  std::vector<Piece> pieces;
};

struct VthbFile {
  glm::dvec3 origin{0.0};
  std::map<std::int64_t, VthbLevel> levels;
  int emptyBlocks = 0;  // DataSets without a file (held by no process when written)
};

class VthbScanner {
 public:
  explicit VthbScanner(const std::string& path) : path_(path) {}

  VthbFile scan() {
    scanXmlElements(path_, std::int64_t{256} << 20, "a .vthb index file",
                    [this](const std::string& name, const XmlAttributes& values) { start(name, values); });
    if (!sawRoot_) fail(path_, "no <vtkOverlappingAMR> or <vtkHierarchicalBoxDataSet> element");
    if (file_.levels.empty()) fail(path_, "holds no <Block level=...> with data sets");
    return file_;
  }

 private:
  void start(const std::string& name, const XmlAttributes& values) {
    if (name == "VTKFile") {
      const std::string type = values.count("type") ? values.at("type") : "";
      if (type != "vtkOverlappingAMR" && type != "vtkHierarchicalBoxDataSet")
        fail(path_, "VTKFile type \"" + type + "\" is not overlapping AMR (vtkOverlappingAMR)");
      const std::string version = values.count("version") ? values.at("version") : "";
      if (version != "1.1")
        fail(path_, "VTKFile version \"" + version + "\": vl3 reads overlapping AMR version 1.1 (with amr_box)");
    } else if (name == "vtkOverlappingAMR" || name == "vtkHierarchicalBoxDataSet") {
      sawRoot_ = true;
      const auto o = vti::attributeNumbers<3>(path_, "origin", xmlAttribute(path_, values, "origin", name));
      file_.origin = {o[0], o[1], o[2]};
      const std::string grid = values.count("grid_description") ? values.at("grid_description") : "XYZ";
      if (grid != "XYZ")
        fail(path_, "grid_description \"" + grid + "\": vl3 renders 3D (XYZ) AMR, not 1D or 2D slices");
    } else if (name == "Block") {
      if (!sawRoot_) fail(path_, "<Block> outside the AMR element");
      level_ = parseIntegerField(path_, "Block level", xmlAttribute(path_, values, "level", name), 0, 63);
      const auto s = vti::attributeNumbers<3>(path_, "spacing", xmlAttribute(path_, values, "spacing", name));
      VthbLevel& level = file_.levels[level_];
      level.spacing = {s[0], s[1], s[2]};
      for (int a = 0; a < 3; ++a)
        if (!(level.spacing[a] > 0.0))
          fail(path_, "level " + std::to_string(level_) + "'s spacing is not positive on every axis");
    } else if (name == "DataSet") {
      if (level_ < 0) fail(path_, "<DataSet> outside a <Block level=...>");
      if (!values.count("file")) {
        ++file_.emptyBlocks;
        return;
      }
      const auto box = vti::attributeNumbers<6>(path_, "amr_box", xmlAttribute(path_, values, "amr_box", name));
      Piece piece;
      for (int a = 0; a < 3; ++a) {
        const double lo = box[static_cast<std::size_t>(2 * a)], hi = box[static_cast<std::size_t>(2 * a + 1)];
        if (lo != std::floor(lo) || hi != std::floor(hi) || hi < lo || std::abs(lo) > 1e9 || std::abs(hi) > 1e9)
          fail(path_, "amr_box=\"" + values.at("amr_box") + "\" is not a box of whole cell indices");
        piece.lo[a] = static_cast<std::int64_t>(lo);
        piece.hi[a] = static_cast<std::int64_t>(hi);
      }
      piece.file = joinPath(directoryOf(path_), values.at("file"));
      file_.levels[level_].pieces.push_back(piece);
    }
  }

  std::string path_;
  VthbFile file_;
  std::int64_t level_ = -1;
  bool sawRoot_ = false;
};

// The hierarchy's shape (no values): levels in order, ratios from the spacings, indices
// counted from the coarsest level's lowest box.
struct VthbLayout {
  VthbFile file;
  AmrHierarchy hierarchy;
  std::vector<std::vector<Piece>> pieces;  // per level, in the order of hierarchy boxes
  std::vector<glm::dvec3> spacing;
  std::vector<Index3> shift;  // per level: subtracted from amr_box indices
};

VthbLayout readLayout(const std::string& path) {
  VthbLayout layout;
  layout.file = VthbScanner(path).scan();
  AmrHierarchy& h = layout.hierarchy;
  h.where = path;
  std::int64_t expected = 0;
  for (const auto& [index, level] : layout.file.levels) {
    if (index != expected++)
      fail(path, "has no level " + std::to_string(expected - 1) + " below level " + std::to_string(index));
    if (level.pieces.empty()) fail(path, "level " + std::to_string(index) + " has no data set with a file");
  }
  const VthbLevel& coarse = layout.file.levels.begin()->second;
  Index3 lo = coarse.pieces.front().lo, hi = coarse.pieces.front().hi;
  for (const Piece& piece : coarse.pieces) {
    lo = glm::min(lo, piece.lo);
    hi = glm::max(hi, piece.hi);
  }
  h.coarseCells = hi - lo + Index3(1);
  h.coarseCellSize = coarse.spacing;
  h.domainLo = layout.file.origin + glm::dvec3(lo) * coarse.spacing;
  Index3 refinement(1);
  for (const auto& [index, level] : layout.file.levels) {
    AmrLevel amr;
    if (index > 0) {
      const glm::dvec3 below = layout.spacing.back();
      for (int a = 0; a < 3; ++a) {
        const double ratio = below[a] / level.spacing[a];
        const double whole = std::round(ratio);
        if (whole < 1.0 || std::abs(ratio - whole) > 1e-3 * whole)
          fail(path, "level " + std::to_string(index) + "'s spacing is not level " + std::to_string(index - 1) +
                         "'s divided by a whole refinement ratio");
        amr.ratio[a] = static_cast<std::int64_t>(whole);
      }
      refinement *= amr.ratio;
    }
    layout.spacing.push_back(level.spacing);
    layout.shift.push_back(lo * refinement);
    for (const Piece& piece : level.pieces) {
      AmrBox box;
      box.lo = piece.lo - layout.shift.back();
      box.hi = piece.hi - layout.shift.back();
      amr.boxes.push_back(box);
    }
    layout.pieces.push_back(level.pieces);
    h.levels.push_back(amr);
  }
  return layout;
}

// What a piece is read with: the user's array and component, nothing of the index file's.
LoadOptions pieceOptionsOf(const LoadOptions& options) {
  LoadOptions piece;
  piece.array = options.array;
  piece.component = options.component;
  return piece;
}

// One piece's chosen cell array, checked against where its amr_box puts it.
void readPiece(const VthbLayout& layout, std::size_t level, const Piece& piece, const LoadOptions& options,
               AmrBox& box) {
  const Volume volume = vti::loadFile(piece.file, pieceOptionsOf(options));
  const Index3 cells = box.cells();
  if (volume.dims() != cells)
    fail(piece.file, "holds " + std::to_string(volume.dims().x) + "x" + std::to_string(volume.dims().y) + "x" +
                         std::to_string(volume.dims().z) + " cells, but its amr_box has " + std::to_string(cells.x) +
                         "x" + std::to_string(cells.y) + "x" + std::to_string(cells.z));
  const glm::dvec3 spacing = layout.spacing[level];
  const glm::dvec3 expected = layout.file.origin + (glm::dvec3(piece.lo) + 0.5) * spacing;
  for (int a = 0; a < 3; ++a)
    if (std::abs(volume.geometry().origin[a] - expected[a]) > 1e-3 * spacing[a])
      fail(piece.file, std::string("lies at ") + std::to_string(volume.geometry().origin[a]) + " on axis " + "xyz"[a] +
                           ", not where its amr_box puts it (" + std::to_string(expected[a]) + ")");
  box.values.resize(static_cast<std::size_t>(cells.x * cells.y * cells.z));
  std::size_t next = 0;
  for (std::int64_t z = 0; z < cells.z; ++z)
    for (std::int64_t y = 0; y < cells.y; ++y)
      for (std::int64_t x = 0; x < cells.x; ++x) box.values[next++] = static_cast<float>(volume.value(x, y, z));
}

// The pieces samples in global points [lo, hi] can read (all when `bounds` is null), as a field.
SparseField readHierarchy(const std::string& path, const LoadOptions& options, const Index3* bounds) {
  VthbLayout layout = readLayout(path);
  // Pieces share their arrays: the first says whether the chosen one is cell data (a piece
  // that differs fails its amr_box cell count).
  const std::string& first = layout.pieces.front().front().file;
  const FileDescription description = vti::describeFile(first, pieceOptionsOf(options));
  for (const auto& array : description.arrays)
    if (array.name == description.chosen && array.association != "cell")
      fail(first, "array '" + array.name + "' is point data; vl3 reads overlapping AMR cell data (--array NAME)");
  for (std::size_t l = 0; l < layout.pieces.size(); ++l) {
    std::vector<AmrBox> kept;
    for (std::size_t p = 0; p < layout.pieces[l].size(); ++p) {
      AmrBox box = layout.hierarchy.levels[l].boxes[p];
      if (bounds && !amrBoxReaches(layout.hierarchy, l, box.lo, box.hi, bounds[0], bounds[1])) continue;
      readPiece(layout, l, layout.pieces[l][p], options, box);
      kept.push_back(std::move(box));
    }
    layout.hierarchy.levels[l].boxes = std::move(kept);
  }
  return amrField(layout.hierarchy);
}

class VthbLoader final : public SparseLoader {
 public:
  std::string name() const override { return "vthb"; }
  std::vector<std::string> extensions() const override { return {".vthb", ".vth"}; }
  bool sniff(std::span<const std::byte> head) const override {
    const std::string text(reinterpret_cast<const char*>(head.data()), head.size());
    return text.find("<VTKFile") != std::string::npos && (text.find("vtkOverlappingAMR") != std::string::npos ||
                                                          text.find("vtkHierarchicalBoxDataSet") != std::string::npos);
  }

  std::optional<VolumeInfo> probe(const std::string& path, const LoadOptions& options) const override {
    (void)options;
    return VolumeInfo{amrGeometry(readLayout(path).hierarchy), VoxelType::Float32};
  }

  FileDescription describe(const std::string& path, const LoadOptions& options) const override {
    const VthbLayout layout = readLayout(path);
    FileDescription description = vti::describeFile(layout.pieces.front().front().file, pieceOptionsOf(options));
    description.notes.clear();
    std::size_t pieces = 0;
    for (const auto& level : layout.pieces) pieces += level.size();
    std::string first = "VTK overlapping AMR: " + std::to_string(layout.pieces.size()) + " levels, " +
                        std::to_string(pieces) + " .vti pieces (arrays as in the first)";
    if (layout.file.emptyBlocks > 0)
      first += ", " + std::to_string(layout.file.emptyBlocks) + " data sets without a file (skipped)";
    description.notes.push_back(first);
    for (const auto& line : describeAmr(layout.hierarchy)) description.notes.push_back(line);
    return description;
  }

 protected:
  // Only the pieces whose cells samples within `bounds` can read are opened, into the whole
  // lattice's levels (`origin` stays 0); sparseRegion then keeps the rank's window.
  SparseField readField(const std::string& path, const LoadOptions& options, const Index3* bounds,
                        Index3& /*origin*/) const override {
    return readHierarchy(path, options, bounds);
  }
};

}  // namespace

void registerVthbLoader(LoaderRegistry& registry) {
  registry.addType<VthbLoader>("vthb", 0,
                               "VTK overlapping AMR (.vthb 1.1 with .vti pieces): levels of blocks, cell data, kept "
                               "sparse");
}

}  // namespace vl3
