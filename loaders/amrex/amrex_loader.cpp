// Loader 'amrex': AMReX/BoxLib plotfiles (a folder with a Header, Level_N/Cell_H and the FAB
// files they name), read level by level into an AMR hierarchy kept sparse (docs/sparse.md).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/loaders/amr.hpp"
#include "vl3/loaders/sparse_loader.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

constexpr const char* kPlotfileVersion = "HyperCLaw-V1.1";
constexpr std::int64_t kLargestHeader = std::int64_t{64} << 20;  // a Header or Cell_H, in bytes

// Every integer in `text` (AMReX writes boxes and FAB headers as integers among brackets,
// commas and spaces), each error naming `where` and `what`.
std::vector<std::int64_t> integersIn(const std::string& where, const std::string& what, const std::string& text) {
  std::vector<std::int64_t> values;
  std::string digits;
  for (const char c : text + " ") {
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '-') {
      digits += c;
    } else if (!digits.empty()) {
      values.push_back(parseIntegerField(where, what, digits, -(std::int64_t{1} << 40), std::int64_t{1} << 40));
      digits.clear();
    }
  }
  return values;
}

// Reads AMReX's text headers: words, numbers and parenthesised boxes, each error naming the file.
class HeaderText {
 public:
  explicit HeaderText(const std::string& path) : path_(path) {
    if (fileSize(path) > kLargestHeader) fail(path, "is larger than any AMReX header (64 MiB); not a plotfile header");
    text_ = readTextFile(path);
  }
  const std::string& path() const { return path_; }

  std::string line(const std::string& what) {
    if (lineNumber_ > 0) skipLineEnd();
    if (at_ >= text_.size()) fail(path_, "ends before " + what);
    const std::size_t end = std::min(text_.find('\n', at_), text_.size());
    std::string result = trim(text_.substr(at_, end - at_));
    at_ = end;
    ++lineNumber_;
    return result;
  }
  // The next line as a reader of its own, its errors naming the line: the Header is read line
  // by line (as yt reads it), so what a line holds is counted on that line.
  HeaderText nextLine(const std::string& what) {
    std::string text = line(what);
    return HeaderText(path_ + " line " + std::to_string(lineNumber_), std::move(text));
  }
  // Nothing may follow on a line read whole.
  void end(const std::string& what) {
    if (!atEnd()) fail(path_, what + ": unexpected '" + text_.substr(at_) + "' after it");
  }
  bool atEnd() {
    skipSpace();
    return at_ >= text_.size();
  }
  std::string word(const std::string& what) {
    skipSpace();
    if (at_ >= text_.size()) fail(path_, "ends before " + what);
    const std::size_t start = at_;
    while (at_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[at_]))) ++at_;
    return text_.substr(start, at_ - start);
  }
  double number(const std::string& what) { return parseNumberField(path_, what, word(what)); }
  std::int64_t integer(const std::string& what, std::int64_t minimum, std::int64_t maximum) {
    return parseIntegerField(path_, what, word(what), minimum, maximum);
  }
  // "((lo) (hi) (type))" or "(lo)": every integer up to the matching parenthesis.
  std::vector<std::int64_t> parenthesised(const std::string& what) {
    skipSpace();
    if (at_ >= text_.size() || text_[at_] != '(') fail(path_, what + ": expected '('");
    const std::size_t start = at_;
    int depth = 0;
    do {
      if (at_ >= text_.size()) fail(path_, what + ": ends before its closing ')'");
      depth += text_[at_] == '(' ? 1 : (text_[at_] == ')' ? -1 : 0);
      ++at_;
    } while (depth > 0);
    return integersIn(path_, what, text_.substr(start, at_ - start));
  }
  // A cell-centred box "((lo) (hi) (type))", as inclusive lo and hi.
  void box(const std::string& what, Index3& lo, Index3& hi) {
    const auto v = parenthesised(what);
    if (v.size() != 9) fail(path_, what + ": expected ((lo) (hi) (type)) with three numbers each (3D plotfiles)");
    if (v[6] != 0 || v[7] != 0 || v[8] != 0)
      fail(path_, what + ": a node-centred box; vl3 reads cell-centred plotfile data");
    lo = Index3(v[0], v[1], v[2]);
    hi = Index3(v[3], v[4], v[5]);
    if (glm::any(glm::lessThan(hi, lo))) fail(path_, what + ": ends before it starts");
  }

 private:
  void skipSpace() {
    while (at_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[at_]))) ++at_;
  }
  void skipLineEnd() {
    if (at_ < text_.size() && text_[at_] == '\r') ++at_;
    if (at_ < text_.size() && text_[at_] == '\n') ++at_;
  }
  HeaderText(std::string where, std::string text) : path_(std::move(where)), text_(std::move(text)) {}
  std::string path_, text_;
  std::size_t at_ = 0;
  int lineNumber_ = 0;
};

// One FAB of a level: its valid box and where its data lies.
struct FabPlace {
  Index3 lo, hi;
  std::string file;
  std::int64_t offset = 0;
};

struct PlotLevel {
  Index3 domainLo, domainHi;
  glm::dvec3 cellSize;
  int ratio = 1;       // as the Header writes it, to the next finer level
  std::string prefix;  // "Level_1/Cell"
  std::vector<FabPlace> fabs;
};

struct Plotfile {
  std::string folder;
  std::vector<std::string> fields;
  double time = 0.0;
  glm::dvec3 probLo;
  std::vector<PlotLevel> levels;
};

std::string plotfileFolder(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_directory(path, ec) ? path : directoryOf(path);
}

// A line of exactly `count` numbers.
std::vector<double> numbersOnLine(HeaderText& header, const std::string& what, std::size_t count) {
  HeaderText line = header.nextLine(what);
  std::vector<double> values;
  for (std::size_t i = 0; i < count; ++i) values.push_back(line.number(what));
  line.end(what + " (" + std::to_string(count) + " numbers)");
  return values;
}

std::int64_t integerLine(HeaderText& header, const std::string& what, std::int64_t minimum, std::int64_t maximum) {
  HeaderText line = header.nextLine(what);
  const std::int64_t value = line.integer(what, minimum, maximum);
  line.end(what);
  return value;
}

// Level l's lines: "level boxes time", the step, each box's corners (a line per axis), the prefix.
void readLevelBoxes(HeaderText& header, Plotfile& plot, std::size_t level) {
  const std::string what = "level " + std::to_string(level);
  HeaderText head = header.nextLine(what + " (level, box count, time)");
  if (head.integer(what + " number", 0, 1000) != static_cast<std::int64_t>(level))
    fail(head.path(), what + ": levels are out of order");
  const std::int64_t boxes = head.integer(what + " box count", 1, 1 << 24);
  head.number(what + " time");
  head.end(what + " (level, box count, time)");
  integerLine(header, what + " step", 0, std::numeric_limits<std::int64_t>::max());
  for (std::int64_t b = 0; b < boxes * 3; ++b) numbersOnLine(header, what + " box corners (low, high)", 2);
  HeaderText prefixLine = header.nextLine(what + " data prefix (Level_N/Cell)");
  std::string& prefix = plot.levels[level].prefix;
  prefix = prefixLine.word(what + " data prefix (Level_N/Cell)");
  prefixLine.end(what + " data prefix");
  if (prefix.find("..") != std::string::npos || prefix.front() == '/')
    fail(header.path(), what + ": data prefix '" + prefix + "' leaves the plotfile folder");
  plot.levels[level].fabs.resize(static_cast<std::size_t>(boxes));
}

// The ratios line: AMReX's writer puts one ratio per level below the finest; other writers put
// one per level, the finest's included (its value unused). Any other count is refused.
void readRatios(HeaderText& header, Plotfile& plot) {
  HeaderText line = header.nextLine("the refinement ratios");
  std::vector<std::int64_t> ratios;
  while (!line.atEnd()) ratios.push_back(line.integer("a refinement ratio", 1, 64));
  const std::size_t below = plot.levels.size() - 1;
  if (ratios.size() != below && ratios.size() != below + 1)
    fail(line.path(), "holds " + std::to_string(ratios.size()) + " refinement ratios; a plotfile of " +
                          std::to_string(plot.levels.size()) + " levels has " + std::to_string(below) +
                          " (one per level below the finest, as AMReX writes) or " + std::to_string(below + 1) +
                          " (one per level)");
  for (std::size_t l = 0; l < below; ++l) plot.levels[l].ratio = static_cast<int>(ratios[l]);
}

// The plotfile's Header, line by line: fields, domain per level, cell sizes, boxes per level.
Plotfile readHeader(const std::string& path) {
  Plotfile plot;
  plot.folder = plotfileFolder(path);
  const std::string headerPath = joinPath(plot.folder, "Header");
  if (!std::filesystem::exists(headerPath)) fail(plot.folder, "has no Header file; not an AMReX plotfile");
  HeaderText header(headerPath);
  const std::string version = header.line("the version line");
  if (version != kPlotfileVersion)
    fail(headerPath, "starts with '" + version + "', not " + kPlotfileVersion + " (an AMReX plotfile header)");
  const auto fields = integerLine(header, "the number of fields", 1, 100000);
  for (std::int64_t f = 0; f < fields; ++f) plot.fields.push_back(header.line("field names"));
  const auto dimensions = integerLine(header, "the space dimension", 1, 3);
  if (dimensions != 3)
    fail(headerPath, "is a " + std::to_string(dimensions) + "D plotfile; vl3 renders 3D plotfiles only");
  plot.time = numbersOnLine(header, "the time", 1)[0];
  const auto finest = integerLine(header, "the finest level", 0, 63);
  plot.levels.resize(static_cast<std::size_t>(finest + 1));
  const auto lo = numbersOnLine(header, "the domain's low corner", 3);
  plot.probLo = glm::dvec3(lo[0], lo[1], lo[2]);
  numbersOnLine(header, "the domain's high corner", 3);  // the domain boxes and cell sizes place it
  readRatios(header, plot);
  HeaderText domains = header.nextLine("the level domains");
  for (auto& level : plot.levels) domains.box("a level's domain", level.domainLo, level.domainHi);
  domains.end("the level domains (one box per level)");
  HeaderText steps = header.nextLine("the level steps");
  for (std::int64_t l = 0; l <= finest; ++l) steps.integer("level steps", 0, std::numeric_limits<std::int64_t>::max());
  steps.end("the level steps (one per level)");
  for (auto& level : plot.levels) {
    const auto size = numbersOnLine(header, "a level's cell size", 3);
    for (int a = 0; a < 3; ++a) {
      level.cellSize[a] = size[static_cast<std::size_t>(a)];
      if (!(level.cellSize[a] > 0.0)) fail(headerPath, "a level's cell size is not positive");
    }
  }
  if (integerLine(header, "the coordinate system", 0, 2) != 0)
    fail(headerPath, "uses curvilinear (RZ or spherical) coordinates; vl3 renders Cartesian plotfiles");
  integerLine(header, "the boundary width", 0, 1 << 20);
  for (std::size_t l = 0; l < plot.levels.size(); ++l) readLevelBoxes(header, plot, l);
  return plot;
}

// The per-FAB minima and maxima that follow (written by AMReX, optional in older files):
// "boxes,fields" then a comma-ended line per FAB, twice. Read to the end, so a Cell_H cut
// short there is refused too.
void readMinMax(HeaderText& cells, std::int64_t boxes, std::int64_t fields) {
  for (const char* which : {"minima", "maxima"}) {
    if (std::string(which) == "minima" && cells.atEnd()) return;
    const std::string shape = cells.word(std::string("the FAB ") + which);
    if (shape != std::to_string(boxes) + "," + std::to_string(fields))
      fail(cells.path(), std::string("the FAB ") + which + " are headed '" + shape + "', not '" +
                             std::to_string(boxes) + "," + std::to_string(fields) + "'");
    for (std::int64_t b = 0; b < boxes; ++b) {
      const std::string row = cells.word(std::string("the FAB ") + which + " (truncated?)");
      if (std::count(row.begin(), row.end(), ',') != fields)
        fail(cells.path(), std::string("a row of FAB ") + which + " holds other than " + std::to_string(fields) +
                               " values (truncated?)");
    }
  }
}

// Level l's Cell_H: its boxes and the FAB file and offset of each.
void readCellHeader(Plotfile& plot, std::size_t l, std::size_t fieldCount) {
  PlotLevel& level = plot.levels[l];
  const std::string path = joinPath(plot.folder, level.prefix + "_H");
  if (!std::filesystem::exists(path)) fail(path, "is missing (level " + std::to_string(l) + "'s FAB header)");
  HeaderText cells(path);
  if (cells.integer("the VisMF version", 0, 100) != 1)
    fail(path, "is not a version-1 VisMF header (one FAB header per box); vl3 reads plotfiles AMReX writes by default");
  cells.integer("how it was written", 0, 10);
  if (cells.integer("the number of components", 1, 100000) != static_cast<std::int64_t>(fieldCount))
    fail(path, "holds a different number of components than the Header has fields");
  cells.word("the ghost width");                         // FABs carry their own (grown) boxes; the valid box is kept
  const std::string open = cells.word("the box array");  // "(count" then a hash, "0"
  if (open.size() < 2 || open.front() != '(') fail(path, "the box array does not start with '(count'");
  const auto boxCount = parseIntegerField(path, "the box count", open.substr(1), 0, 1 << 24);
  cells.word("the box array's hash");
  if (boxCount != static_cast<std::int64_t>(level.fabs.size()))
    fail(path, "lists " + std::to_string(boxCount) + " boxes; the Header says level " + std::to_string(l) + " has " +
                   std::to_string(level.fabs.size()));
  for (auto& fab : level.fabs) cells.box("a box", fab.lo, fab.hi);
  if (cells.word("the box array's closing ')'") != ")") fail(path, "the box array does not end with ')'");
  if (cells.integer("the FAB count", 0, 1 << 24) != boxCount)
    fail(path, "names a different number of FABs than it has boxes");
  const std::string folder = directoryOf(joinPath(plot.folder, level.prefix));
  for (auto& fab : level.fabs) {
    if (cells.word("FabOnDisk:") != "FabOnDisk:") fail(path, "expected a 'FabOnDisk: FILE OFFSET' line");
    const std::string name = cells.word("a FAB file name");
    if (name.find("..") != std::string::npos || name.front() == '/')
      fail(path, "FAB file '" + name + "' lies outside the level's folder");
    fab.file = joinPath(folder, name);
    fab.offset = cells.integer("a FAB offset", 0, std::numeric_limits<std::int64_t>::max());
  }
  readMinMax(cells, boxCount, static_cast<std::int64_t>(fieldCount));
}

// The real type a FAB header describes: IEEE float or double, either byte order.
struct RealFormat {
  int bytes = 8;
  Endian endian = Endian::Little;
  Index3 lo, hi;
  std::int64_t components = 0;
};

RealFormat parseFabHeader(const std::string& file, const std::string& line) {
  if (line.rfind("FAB ", 0) != 0) fail(file, "expected a FAB header ('FAB ((...') at the FAB's offset");
  const std::vector<std::int64_t> v = integersIn(file, "the FAB header", line.substr(4));
  static const std::vector<std::int64_t> doubleFormat = {64, 11, 52, 0, 1, 12, 0, 1023};
  static const std::vector<std::int64_t> floatFormat = {32, 8, 23, 0, 1, 9, 0, 127};
  RealFormat format;
  if (v.empty() || (v[0] != 8 && v[0] != 4)) fail(file, "FAB header '" + line + "': reals are not 4 or 8 bytes");
  format.bytes = static_cast<int>(v[0]);
  const auto& expected = format.bytes == 8 ? doubleFormat : floatFormat;
  const std::size_t n = static_cast<std::size_t>(format.bytes);
  if (v.size() != 1 + 8 + 1 + n + 9 + 1 || !std::equal(expected.begin(), expected.end(), v.begin() + 1) ||
      v[9] != format.bytes)
    fail(file, "FAB header '" + line + "' does not describe IEEE float or double cell data in 3D");
  std::vector<std::int64_t> order(v.begin() + 10, v.begin() + 10 + static_cast<std::ptrdiff_t>(n));
  bool little = true, big = true;
  for (std::size_t i = 0; i < n; ++i) {
    little = little && order[i] == static_cast<std::int64_t>(n - i);
    big = big && order[i] == static_cast<std::int64_t>(i + 1);
  }
  if (!little && !big) fail(file, "FAB header '" + line + "': a byte order that is neither little nor big endian");
  format.endian = little ? Endian::Little : Endian::Big;
  const std::size_t b = 10 + n;
  format.lo = Index3(v[b], v[b + 1], v[b + 2]);
  format.hi = Index3(v[b + 3], v[b + 4], v[b + 5]);
  if (v[b + 6] != 0 || v[b + 7] != 0 || v[b + 8] != 0) fail(file, "FAB header '" + line + "': a node-centred FAB");
  format.components = v[b + 9];
  return format;
}

// The FAB header at a FAB's offset, where its data starts (the byte after the header line)
// and the size of its file.
RealFormat fabFormat(const FabPlace& fab, std::int64_t& dataStart, std::int64_t& size) {
  size = fileSize(fab.file);
  if (fab.offset >= size) fail(fab.file, "a FAB offset (" + std::to_string(fab.offset) + ") lies past its end");
  const auto head = readFileBytes(fab.file, fab.offset, std::min<std::int64_t>(size - fab.offset, 1024));
  const std::string text(reinterpret_cast<const char*>(head.data()), head.size());
  const std::size_t end = text.find('\n');
  if (end == std::string::npos) fail(fab.file, "no complete FAB header line at offset " + std::to_string(fab.offset));
  dataStart = fab.offset + static_cast<std::int64_t>(end) + 1;
  return parseFabHeader(fab.file, text.substr(0, end));
}

// Component `field` of one FAB, cut to its valid box, as float.
AmrBox readFab(const FabPlace& fab, std::size_t field, std::size_t fieldCount, const Index3& domainLo) {
  std::int64_t dataStart = 0, fileBytes = 0;
  const RealFormat format = fabFormat(fab, dataStart, fileBytes);
  if (format.components != static_cast<std::int64_t>(fieldCount))
    fail(fab.file, "a FAB holds " + std::to_string(format.components) + " components, not the Header's " +
                       std::to_string(fieldCount));
  if (glm::any(glm::lessThan(fab.lo, format.lo)) || glm::any(glm::greaterThan(fab.hi, format.hi)))
    fail(fab.file, "a FAB's box does not contain the box Cell_H gives it");
  const Index3 stored = format.hi - format.lo + Index3(1);
  const std::int64_t storedCells = checkedVoxelCount(stored, fab.file);
  // Only the chosen component's bytes are read: components follow one another in a FAB.
  const std::int64_t bytesPerComponent = storedCells * format.bytes;
  const std::int64_t start = dataStart + static_cast<std::int64_t>(field) * bytesPerComponent;
  if (dataStart + format.components * bytesPerComponent > fileBytes)
    fail(fab.file, "the FAB at offset " + std::to_string(fab.offset) + " needs " +
                       std::to_string(format.components * bytesPerComponent) + " bytes after its header; the file " +
                       "ends first (truncated?)");
  std::vector<std::byte> bytes = readFileBytes(fab.file, start, bytesPerComponent);
  toNativeEndian(bytes, format.bytes == 8 ? VoxelType::Float64 : VoxelType::Float32, format.endian);
  AmrBox box;
  box.lo = fab.lo - domainLo;
  box.hi = fab.hi - domainLo;
  const Index3 cells = box.cells();
  box.values.resize(static_cast<std::size_t>(cells.x * cells.y * cells.z));
  auto copyValid = [&](auto real) {  // the valid box out of the (possibly ghost-grown) stored one
    using Real = decltype(real);
    std::size_t next = 0;
    for (std::int64_t z = fab.lo.z; z <= fab.hi.z; ++z)
      for (std::int64_t y = fab.lo.y; y <= fab.hi.y; ++y) {
        const Index3 s = Index3(fab.lo.x, y, z) - format.lo;
        const std::byte* row =
            bytes.data() + static_cast<std::size_t>(s.x + stored.x * (s.y + stored.y * s.z)) * sizeof(Real);
        for (std::int64_t x = 0; x < cells.x; ++x, row += sizeof(Real)) {
          std::memcpy(&real, row, sizeof(Real));
          box.values[next++] = static_cast<float>(real);
        }
      }
  };
  if (format.bytes == 8)
    copyValid(0.0);
  else
    copyValid(0.0f);
  return box;
}

std::size_t chooseField(const std::string& folder, const Plotfile& plot, const std::string& wanted) {
  if (wanted.empty()) return 0;
  for (std::size_t f = 0; f < plot.fields.size(); ++f)
    if (plot.fields[f] == wanted) return f;
  std::string list;
  for (const auto& name : plot.fields) list += (list.empty() ? "" : ", ") + name;
  fail(folder, "no field named '" + wanted + "' (fields: " + list + ")");
}

// The Header and every Cell_H, checked against each other: the hierarchy without values.
struct PlotLayout {
  Plotfile plot;
  AmrHierarchy hierarchy;
};

PlotLayout readLayout(const std::string& path) {
  PlotLayout layout;
  Plotfile& plot = layout.plot;
  plot = readHeader(path);
  AmrHierarchy& h = layout.hierarchy;
  h.where = plot.folder;
  const PlotLevel& coarse = plot.levels.front();
  h.coarseCells = coarse.domainHi - coarse.domainLo + Index3(1);
  h.coarseCellSize = coarse.cellSize;
  h.domainLo = plot.probLo + glm::dvec3(coarse.domainLo) * coarse.cellSize;
  for (std::size_t l = 0; l < plot.levels.size(); ++l) {
    readCellHeader(plot, l, plot.fields.size());
    AmrLevel level;
    const PlotLevel& here = plot.levels[l];
    if (l > 0) {
      const PlotLevel& below = plot.levels[l - 1];
      for (int a = 0; a < 3; ++a) {
        const std::int64_t fine = here.domainHi[a] - here.domainLo[a] + 1;
        const std::int64_t coarser = below.domainHi[a] - below.domainLo[a] + 1;
        if (fine != coarser * below.ratio || here.domainLo[a] != below.domainLo[a] * below.ratio)
          fail(plot.folder + "/Header", "level " + std::to_string(l) + "'s domain is not level " +
                                            std::to_string(l - 1) + "'s refined by its ratio " +
                                            std::to_string(below.ratio));
      }
      level.ratio = Index3(below.ratio);
    }
    for (const FabPlace& fab : here.fabs) {
      AmrBox box;
      box.lo = fab.lo - here.domainLo;
      box.hi = fab.hi - here.domainLo;
      level.boxes.push_back(box);
    }
    h.levels.push_back(level);
  }
  return layout;
}

// The field's values for the boxes samples in global points [lo, hi] can read (all when null).
SparseField readPlotfile(const std::string& path, const LoadOptions& options, const Index3* bounds) {
  PlotLayout layout = readLayout(path);
  const std::size_t field = chooseField(layout.plot.folder, layout.plot, options.array);
  for (std::size_t l = 0; l < layout.plot.levels.size(); ++l) {
    const PlotLevel& level = layout.plot.levels[l];
    std::vector<AmrBox> kept;
    for (std::size_t b = 0; b < level.fabs.size(); ++b) {
      const AmrBox& box = layout.hierarchy.levels[l].boxes[b];
      if (bounds && !amrBoxReaches(layout.hierarchy, l, box.lo, box.hi, bounds[0], bounds[1])) continue;
      kept.push_back(readFab(level.fabs[b], field, layout.plot.fields.size(), level.domainLo));
    }
    layout.hierarchy.levels[l].boxes = std::move(kept);
  }
  return amrField(layout.hierarchy);
}

bool isPlotfileHeader(std::span<const std::byte> head) {
  const std::string text(reinterpret_cast<const char*>(head.data()), head.size());
  return text.rfind(std::string(kPlotfileVersion) + "\n", 0) == 0 ||
         text.rfind(std::string(kPlotfileVersion) + "\r\n", 0) == 0;
}

class AmrexLoader final : public SparseLoader {
 public:
  std::string name() const override { return "amrex"; }
  bool sniff(std::span<const std::byte> head) const override { return isPlotfileHeader(head); }
  // A Header beside Level_0: the version line is checked when it is read, so a wrong one
  // gets the plotfile's message rather than another loader's.
  bool sniffDirectory(const std::string& path) const override {
    std::error_code ec;
    return std::filesystem::is_regular_file(joinPath(path, "Header"), ec) &&
           std::filesystem::is_directory(joinPath(path, "Level_0"), ec);
  }

  std::optional<VolumeInfo> probe(const std::string& path, const LoadOptions& options) const override {
    const PlotLayout layout = readLayout(path);
    chooseField(layout.plot.folder, layout.plot, options.array);
    return VolumeInfo{amrGeometry(layout.hierarchy), VoxelType::Float32};
  }

  FileDescription describe(const std::string& path, const LoadOptions& options) const override {
    const PlotLayout layout = readLayout(path);
    FileDescription description;
    const PlotLevel& coarse = layout.plot.levels.front();
    std::int64_t dataStart = 0, fileBytes = 0;
    const RealFormat format = fabFormat(coarse.fabs.front(), dataStart, fileBytes);
    for (const auto& name : layout.plot.fields)
      description.arrays.push_back({name, "cell", format.bytes == 8 ? "float64" : "float32", 1, {}});
    description.chosen = layout.plot.fields[chooseField(layout.plot.folder, layout.plot, options.array)];
    std::ostringstream header;
    header << "AMReX plotfile (" << kPlotfileVersion << "), time " << layout.plot.time << ", "
           << layout.plot.levels.size() << " levels, FAB data " << (format.bytes == 8 ? "float64 " : "float32 ")
           << (format.endian == Endian::Little ? "little" : "big") << "-endian, read as float32";
    description.notes.push_back(header.str());
    for (const auto& line : describeAmr(layout.hierarchy)) description.notes.push_back(line);
    return description;
  }

 protected:
  // Only the FABs whose cells samples within `bounds` can read are read, into the whole
  // lattice's levels (`origin` stays 0); sparseRegion then keeps the rank's window.
  SparseField readField(const std::string& path, const LoadOptions& options, const Index3* bounds,
                        Index3& /*origin*/) const override {
    return readPlotfile(path, options, bounds);
  }
};

}  // namespace

void registerAmrexLoader(LoaderRegistry& registry) {
  registry.addType<AmrexLoader>("amrex", 0,
                                "AMReX/BoxLib plotfiles (folder with Header, Level_N/Cell_H, FABs): levels of boxes, "
                                "float64/float32, kept sparse");
}

}  // namespace vl3
