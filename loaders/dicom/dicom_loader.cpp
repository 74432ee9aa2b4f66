// DICOM series loader: slices from a folder or a list, read with DCMTK, sorted by position
// along the slice normal, checked for consistency, rescaled to modality values.
#include <dcmtk/config/osconfig.h>
// osconfig.h must come first.
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcfilefo.h>
#include <dcmtk/dcmdata/dcpixel.h>
#include <dcmtk/dcmdata/dcrledrg.h>
#include <dcmtk/dcmjpeg/djdecode.h>
#include <dcmtk/oflog/oflog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

namespace fs = std::filesystem;
constexpr std::string_view kScheme = "dicom:";

// What one slice's header says, read without its pixels.
struct Slice {
  std::string file;
  std::string series;
  glm::dvec3 position{0.0};
  bool hasPosition = false;
  glm::dvec3 row{1, 0, 0}, column{0, 1, 0};
  int rows = 0, columns = 0, bitsAllocated = 0, bitsStored = 0, samples = 1, frames = 1;
  bool isSigned = false;
  glm::dvec2 pixelSpacing{1.0, 1.0};  // between rows (y), between columns (x)
  double thickness = 0.0;
  double slope = 1.0, intercept = 0.0;
  double along = 0.0;  // position along the normal
};

bool hasDicomPreamble(const std::string& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec) || fs::file_size(file, ec) < 132) return false;
  const auto magic = readFileBytes(file, 128, 4);
  return std::memcmp(magic.data(), "DICM", 4) == 0;
}

// Value `index` of a numeric attribute (IS, DS, US, ...), or `fallback` when it is absent.
double numberOr(DcmItem& ds, const DcmTagKey& tag, double fallback, unsigned long index = 0) {
  DcmElement* element = nullptr;
  if (ds.findAndGetElement(tag, element).bad() || !element || element->getLength() == 0) return fallback;
  Float64 real = 0;
  if (element->getFloat64(real, index).good()) return real;
  Uint16 u16 = 0;
  if (element->getUint16(u16, index).good()) return u16;
  Sint32 s32 = 0;
  if (element->getSint32(s32, index).good()) return s32;
  OFString text;
  if (element->getOFString(text, index).good())
    if (const auto value = parseDouble(trim(text.c_str()))) return *value;
  return fallback;
}

// An integer attribute within [minimum, maximum] (the cast of a wild DS value is refused).
int integerOr(DcmItem& ds, const DcmTagKey& tag, const char* name, int fallback, int minimum, int maximum) {
  const double value = numberOr(ds, tag, fallback);
  if (!(value >= minimum && value <= maximum) || value != std::floor(value))
    fail(name, "value " + std::to_string(value) + " is outside " + std::to_string(minimum) + " to " +
                   std::to_string(maximum));
  return static_cast<int>(value);
}

struct LoadedFile {
  DcmFileFormat format;
  DcmDataset* dataset = nullptr;
};

// Reads a Part 10 file's dataset; values over 4 KiB (the pixels) stay in the file until used.
void loadDicom(const std::string& file, LoadedFile& loaded) {
  if (!hasDicomPreamble(file)) fail(file, "not a DICOM Part 10 file (no 'DICM' after the 128-byte preamble)");
  const OFCondition status = loaded.format.loadFile(file.c_str(), EXS_Unknown, EGL_noChange, 4096, ERM_fileOnly);
  if (status.bad()) fail(file, std::string("not a readable DICOM file (DCMTK: ") + status.text() + ")");
  loaded.dataset = loaded.format.getDataset();
}

Slice readSliceHeader(const std::string& file) {
  LoadedFile loaded;
  loadDicom(file, loaded);
  DcmDataset& ds = *loaded.dataset;
  Slice s;
  s.file = file;
  if (numberOr(ds, DCM_Rows, -1) < 0 || numberOr(ds, DCM_Columns, -1) < 0 || numberOr(ds, DCM_BitsAllocated, -1) < 0 ||
      !ds.tagExists(DCM_PixelData))
    fail(file, "has no image (Rows, Columns, BitsAllocated or PixelData missing)");
  try {
    s.rows = integerOr(ds, DCM_Rows, "Rows (0028,0010)", 0, 1, 65535);
    s.columns = integerOr(ds, DCM_Columns, "Columns (0028,0011)", 0, 1, 65535);
    s.bitsAllocated = integerOr(ds, DCM_BitsAllocated, "BitsAllocated (0028,0100)", 0, 1, 64);
    s.bitsStored = integerOr(ds, DCM_BitsStored, "BitsStored (0028,0101)", s.bitsAllocated, 1, 64);
    s.isSigned = integerOr(ds, DCM_PixelRepresentation, "PixelRepresentation (0028,0103)", 0, 0, 1) == 1;
    s.samples = integerOr(ds, DCM_SamplesPerPixel, "SamplesPerPixel (0028,0002)", 1, 1, 4);
    s.frames = integerOr(ds, DCM_NumberOfFrames, "NumberOfFrames (0028,0008)", 1, 1, 1 << 30);
  } catch (const Error& e) {
    fail(file, e.what());
  }
  OFString series;
  if (ds.findAndGetOFString(DCM_SeriesInstanceUID, series).good()) s.series = trim(series.c_str());
  s.hasPosition = ds.tagExistsWithValue(DCM_ImagePositionPatient);
  for (unsigned a = 0; a < 3; ++a) s.position[static_cast<int>(a)] = numberOr(ds, DCM_ImagePositionPatient, 0.0, a);
  if (ds.tagExistsWithValue(DCM_ImageOrientationPatient)) {
    for (unsigned a = 0; a < 3; ++a) {
      s.row[static_cast<int>(a)] = numberOr(ds, DCM_ImageOrientationPatient, 0.0, a);
      s.column[static_cast<int>(a)] = numberOr(ds, DCM_ImageOrientationPatient, 0.0, a + 3);
    }
    if (!(glm::length(s.row) > 0.5) || !(glm::length(s.column) > 0.5) ||
        std::abs(glm::dot(glm::normalize(s.row), glm::normalize(s.column))) > 1e-3)
      fail(file, "ImageOrientationPatient (0020,0037) does not hold two perpendicular unit vectors");
    s.row = glm::normalize(s.row);
    s.column = glm::normalize(s.column);
  }
  s.pixelSpacing = {numberOr(ds, DCM_PixelSpacing, 1.0, 0), numberOr(ds, DCM_PixelSpacing, 1.0, 1)};
  s.thickness = numberOr(ds, DCM_SliceThickness, 0.0);
  s.slope = numberOr(ds, DCM_RescaleSlope, 1.0);
  s.intercept = numberOr(ds, DCM_RescaleIntercept, 0.0);
  DcmElement* pixels = nullptr;
  const std::int64_t pixelBytes =
      ds.findAndGetElement(DCM_PixelData, pixels).good() && pixels ? static_cast<std::int64_t>(pixels->getLength()) : 0;
  countBytesRead(std::max<std::int64_t>(0, fileSize(file) - pixelBytes));  // all but the pixels
  if (s.rows <= 0 || s.columns <= 0)
    fail(file, "image of " + std::to_string(s.columns) + " x " + std::to_string(s.rows) + " pixels");
  if (s.samples != 1)
    fail(file, "SamplesPerPixel is " + std::to_string(s.samples) + ": vl3 reads grey-scale (one sample) images");
  if (s.frames != 1)
    fail(file, "holds " + std::to_string(s.frames) + " frames: vl3 reads series of single-frame slices");
  if (s.bitsAllocated != 8 && s.bitsAllocated != 16 && s.bitsAllocated != 32)
    fail(file, "BitsAllocated is " + std::to_string(s.bitsAllocated) + " (8, 16 or 32 are read)");
  if (s.bitsStored < 1 || s.bitsStored > s.bitsAllocated)
    fail(file, "BitsStored " + std::to_string(s.bitsStored) + " does not fit BitsAllocated " +
                   std::to_string(s.bitsAllocated));
  for (int a = 0; a < 2; ++a)
    if (!(s.pixelSpacing[a] > 0.0) || !std::isfinite(s.pixelSpacing[a]))
      fail(file, "PixelSpacing (0028,0030) must be positive");
  if (!std::isfinite(s.slope) || !std::isfinite(s.intercept) || s.slope == 0.0)
    fail(file, "RescaleSlope/RescaleIntercept must be finite and the slope non-zero");
  return s;
}

VoxelType storedType(const Slice& s) {
  switch (s.bitsAllocated) {
    case 8:
      return s.isSigned ? VoxelType::Int8 : VoxelType::UInt8;
    case 16:
      return s.isSigned ? VoxelType::Int16 : VoxelType::UInt16;
    default:
      return s.isSigned ? VoxelType::Int32 : VoxelType::UInt32;
  }
}

// The files named by the input: a folder's DICOM files, a "dicom:a,b,c" list, or one file.
std::vector<std::string> inputFiles(const std::string& path, int& skipped) {
  std::vector<std::string> files;
  skipped = 0;
  if (path.rfind(kScheme, 0) == 0) {
    std::stringstream list(path.substr(kScheme.size()));
    for (std::string file; std::getline(list, file, ',');)
      if (!trim(file).empty()) files.push_back(trim(file));
    if (files.empty()) fail(path, "names no files (expected dicom:FILE[,FILE...])");
    for (const auto& file : files) fileSize(file);
    return files;
  }
  std::error_code ec;
  if (!fs::is_directory(path, ec)) {
    fileSize(path);
    return {path};
  }
  for (const auto& entry : fs::directory_iterator(path, ec)) {
    const std::string file = entry.path().string();
    if (hasDicomPreamble(file))
      files.push_back(file);
    else
      ++skipped;
  }
  if (ec) fail(path, "cannot list the folder: " + ec.message());
  std::sort(files.begin(), files.end());
  if (files.empty()) fail(path, "folder holds no DICOM files (none has the 'DICM' preamble)");
  return files;
}

// One series, sorted along its normal; every way a series can disagree is refused.
std::vector<Slice> sortedSeries(const std::string& path, std::vector<Slice> slices, const std::string& wanted) {
  std::map<std::string, int> counts;
  for (const auto& s : slices) ++counts[s.series];
  std::string chosen = wanted;
  if (chosen.empty()) {
    if (counts.size() > 1) {
      std::string list;
      for (const auto& [uid, count] : counts)
        list += "\n  " + (uid.empty() ? "(no SeriesInstanceUID)" : uid) + ": " + std::to_string(count) + " slice(s)";
      fail(path, "holds " + std::to_string(counts.size()) + " series; choose one with --array SERIES_UID:" + list);
    }
    chosen = counts.begin()->first;
  } else if (!counts.count(chosen)) {
    fail(path, "no series with SeriesInstanceUID '" + chosen + "'");
  }
  std::erase_if(slices, [&](const Slice& s) { return s.series != chosen; });
  const Slice& first = slices.front();
  const glm::dvec3 normal = glm::cross(first.row, first.column);
  for (auto& s : slices) {
    const auto mismatch = [&](const std::string& what) {
      fail(path, "inconsistent series: " + s.file + " " + what + " " + first.file);
    };
    if (s.rows != first.rows || s.columns != first.columns)
      mismatch("is " + std::to_string(s.columns) + " x " + std::to_string(s.rows) + " pixels, unlike the " +
               std::to_string(first.columns) + " x " + std::to_string(first.rows) + " of");
    if (s.bitsAllocated != first.bitsAllocated || s.isSigned != first.isSigned || s.bitsStored != first.bitsStored)
      mismatch("stores pixels differently (bits or sign) from");
    if (glm::length(s.row - first.row) > 1e-4 || glm::length(s.column - first.column) > 1e-4)
      mismatch("has another orientation than");
    if (glm::length(s.pixelSpacing - first.pixelSpacing) > 1e-6 * glm::length(first.pixelSpacing))
      mismatch("has another pixel spacing than");
    if (slices.size() > 1 && !s.hasPosition) fail(s.file, "has no ImagePositionPatient (0020,0032) to sort by");
    s.along = glm::dot(s.position, normal);
  }
  std::stable_sort(slices.begin(), slices.end(), [](const Slice& a, const Slice& b) { return a.along < b.along; });
  if (slices.size() < 2) return slices;
  const double extent = slices.back().along - slices.front().along;
  const double mean = extent / static_cast<double>(slices.size() - 1);
  for (std::size_t i = 1; i < slices.size(); ++i)
    if (slices[i].along - slices[i - 1].along <= 1e-4 * std::max(1.0, std::abs(mean)))
      fail(path, "inconsistent series: " + slices[i - 1].file + " and " + slices[i].file +
                     " lie at the same position along the slice normal (duplicated slice?)");
  for (std::size_t i = 1; i < slices.size(); ++i) {
    const double gap = slices[i].along - slices[i - 1].along;
    if (std::abs(gap - mean) > 0.01 * mean) {
      std::ostringstream text;
      text << "inconsistent series: slice spacing varies (" << gap << " mm between " << slices[i - 1].file << " and "
           << slices[i].file << ", " << mean << " mm on average); vl3 needs evenly spaced slices";
      fail(path, text.str());
    }
  }
  return slices;
}

Geometry seriesGeometry(const std::vector<Slice>& slices) {
  const Slice& first = slices.front();
  Geometry g;
  g.dims = Index3(first.columns, first.rows, static_cast<std::int64_t>(slices.size()));
  g.spacing.x = first.pixelSpacing[1];
  g.spacing.y = first.pixelSpacing[0];
  g.spacing.z = slices.size() > 1
                    ? (slices.back().along - slices.front().along) / static_cast<double>(slices.size() - 1)
                    : (first.thickness > 0 ? first.thickness : 1.0);
  // World axes are the image's own (row, column, normal), so a tilted series is not sheared.
  const glm::dvec3 normal = glm::cross(first.row, first.column);
  g.origin = {glm::dot(first.position, first.row), glm::dot(first.position, first.column), first.along};
  if (slices.size() == 1) g.origin.z = glm::dot(first.position, normal);
  return g;
}

// Pixels of one slice into its place (decompressed, host byte order), with bits above
// BitsStored masked or sign-extended.
void readSlicePixels(const Slice& slice, std::byte* out, std::size_t bytes) {
  LoadedFile loaded;
  loadDicom(slice.file, loaded);
  DcmElement* element = nullptr;
  if (loaded.dataset->findAndGetElement(DCM_PixelData, element).bad() || !element)
    fail(slice.file, "has no PixelData element");
  if (element->ident() != EVR_PixelData)
    fail(slice.file, "PixelData (7FE0,0010) is not stored as pixel data (wrong value representation)");
  auto* pixels = OFstatic_cast(DcmPixelData*, element);
  Uint32 frameBytes = 0;
  if (pixels->getUncompressedFrameSize(loaded.dataset, frameBytes).bad() || frameBytes < bytes)
    fail(slice.file, "pixel data holds " + std::to_string(frameBytes) + " bytes per frame, the header needs " +
                         std::to_string(bytes));
  std::vector<Uint8> frame(frameBytes);
  Uint32 startFragment = 0;
  OFString colourModel;
  const OFCondition status =
      pixels->getUncompressedFrame(loaded.dataset, 0, startFragment, frame.data(), frameBytes, colourModel, nullptr);
  if (status.bad())
    fail(slice.file, std::string("cannot decode the pixel data (DCMTK: ") + status.text() +
                         "; truncated file or unsupported compression)");
  std::memcpy(out, frame.data(), bytes);
  if (slice.bitsStored == slice.bitsAllocated) return;
  const int shift = 64 - slice.bitsStored;
  dispatchVoxelType(storedType(slice), [&](auto tag) {
    using T = typename decltype(tag)::type;
    if constexpr (std::is_integral_v<T>) {
      T* values = reinterpret_cast<T*>(out);
      for (std::size_t i = 0; i < bytes / sizeof(T); ++i) {
        const auto raw = static_cast<std::uint64_t>(static_cast<std::make_unsigned_t<T>>(values[i])) << shift;
        values[i] = static_cast<T>(slice.isSigned ? static_cast<std::int64_t>(raw) >> shift : raw >> shift);
      }
    }
  });
}

// Modality values: stored * slope + intercept, kept in the stored type when they all fit
// exactly there, else in float32.
Volume rescaled(Volume stored, const std::vector<Slice>& slices) {
  const bool identity =
      std::all_of(slices.begin(), slices.end(), [](const Slice& s) { return s.slope == 1.0 && s.intercept == 0.0; });
  if (identity) return stored;
  const Index3 d = stored.dims();
  auto forEachVoxel = [&](const auto& visit) {
    for (std::int64_t k = 0; k < d.z; ++k)
      for (std::int64_t y = 0; y < d.y; ++y)
        for (std::int64_t x = 0; x < d.x; ++x)
          visit(x, y, k,
                stored.value(x, y, k) * slices[static_cast<std::size_t>(k)].slope +
                    slices[static_cast<std::size_t>(k)].intercept);
  };
  double low = std::numeric_limits<double>::max(), high = std::numeric_limits<double>::lowest();
  forEachVoxel([&](std::int64_t, std::int64_t, std::int64_t, double value) {
    low = std::min(low, value);
    high = std::max(high, value);
  });
  const bool integral = std::all_of(slices.begin(), slices.end(), [](const Slice& s) {
    return s.slope == std::floor(s.slope) && s.intercept == std::floor(s.intercept);
  });
  VoxelType type = VoxelType::Float32;
  for (VoxelType candidate : {stored.type(), VoxelType::Int16, VoxelType::Int32}) {
    const bool fits = integral && dispatchVoxelType(candidate, [&](auto tag) {
                        using T = typename decltype(tag)::type;
                        return std::is_integral_v<T> && low >= static_cast<double>(std::numeric_limits<T>::lowest()) &&
                               high <= static_cast<double>(std::numeric_limits<T>::max());
                      });
    if (fits) {
      type = candidate;
      break;
    }
  }
  // In place when the type stays (each voxel is read before it is written), else a new volume.
  Volume out = type == stored.type() ? stored : Volume(stored.geometry(), type);
  forEachVoxel([&](std::int64_t x, std::int64_t y, std::int64_t k, double value) { out.setValue(x, y, k, value); });
  return out;
}

class DicomLoader final : public Loader {
 public:
  // DCMTK logs warnings to stderr; vl3 reports problems as its own errors. The JPEG and
  // RLE decoders let compressed series load.
  DicomLoader() {
    static const bool once = [] {
      OFLog::configure(OFLogger::FATAL_LOG_LEVEL);
      DJDecoderRegistration::registerCodecs();
      DcmRLEDecoderRegistration::registerCodecs();
      return true;
    }();
    (void)once;
  }
  std::string name() const override { return "dicom"; }
  std::vector<std::string> extensions() const override { return {".dcm", ".dicom"}; }
  std::vector<std::string> schemes() const override { return {std::string(kScheme)}; }
  bool readsDirectories() const override { return true; }
  bool sniff(std::span<const std::byte> head) const override {
    return head.size() >= 132 && std::memcmp(head.data() + 128, "DICM", 4) == 0;
  }

  Volume load(const std::string& path, const LoadOptions& options) const override {
    const auto slices = series(path, options);
    Geometry geometry = seriesGeometry(slices);
    if (options.spacing) geometry.spacing = *options.spacing;
    if (options.origin) geometry.origin = *options.origin;
    const std::int64_t bytes = checkedByteCount(geometry.dims, storedType(slices.front()), path);
    std::int64_t fileBytes = 0;
    for (const auto& slice : slices) fileBytes += fileSize(slice.file);
    checkCompressedCanHold(fileBytes, bytes, path + " (Rows x Columns x slices)");
    Volume stored(geometry, storedType(slices.front()));
    const auto sliceBytes = static_cast<std::size_t>(geometry.dims.x * geometry.dims.y) * voxelSize(stored.type());
    for (std::size_t k = 0; k < slices.size(); ++k) {
      readSlicePixels(slices[k], stored.mutableBytes() + k * sliceBytes, sliceBytes);
      countBytesRead(fileSize(slices[k].file));  // the header again, and the pixels
    }
    return rescaled(std::move(stored), slices);
  }

  FileDescription describe(const std::string& path, const LoadOptions& options) const override {
    const auto slices = series(path, options);
    FileDescription description;
    const Slice& first = slices.front();
    ArrayInfo info;
    info.name = first.series.empty() ? "(no SeriesInstanceUID)" : first.series;
    info.type =
        std::string(voxelTypeName(storedType(first))) + " stored in " + std::to_string(first.bitsStored) + " bits";
    description.arrays.push_back(info);
    description.chosen = info.name;
    std::ostringstream note;
    note << slices.size() << " slice(s) sorted along the normal (" << glm::cross(first.row, first.column).x << ", "
         << glm::cross(first.row, first.column).y << ", " << glm::cross(first.row, first.column).z
         << "); rescale slope " << first.slope << ", intercept " << first.intercept;
    description.notes.push_back(note.str());
    if (skipped_ > 0)
      description.notes.push_back(std::to_string(skipped_) + " non-DICOM file(s) in the folder skipped");
    return description;
  }

 private:
  std::vector<Slice> series(const std::string& path, const LoadOptions& options) const {
    std::vector<Slice> slices;
    for (const auto& file : inputFiles(path, skipped_)) slices.push_back(readSliceHeader(file));
    return sortedSeries(path, std::move(slices), options.array);
  }
  mutable int skipped_ = 0;
};

}  // namespace

void registerDicomLoader(LoaderRegistry& registry) {
  registry.addType<DicomLoader>(
      "dicom", 0, "DICOM series (a folder, a .dcm file, or dicom:A,B,...) through DCMTK, sorted by position");
}

}  // namespace vl3
