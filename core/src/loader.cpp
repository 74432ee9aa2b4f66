// Loader selection: a forced name, then a scheme prefix, then the extension, then
// the file's magic bytes, and raw data when --dims describes it.
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "slab_loader.hpp"
#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

bool startsWith(const std::string& text, const std::string& prefix) { return text.rfind(prefix, 0) == 0; }

constexpr const char* kAmrFormatsRead = "vl3 reads AMR from AMReX plotfiles and VTK overlapping AMR (.vthb)";

// Formats users bring that vl3 does not read, named so the message says what the file is.
void refuseKnownUnsupportedFolder(const std::string& path) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(path, ec))
    if (entry.path().extension() == ".hierarchy")
      fail(path, "is an Enzo output folder (" + entry.path().filename().string() +
                     "); Enzo's HDF5 grids are not read: " + kAmrFormatsRead);
}

void refuseKnownUnsupportedFile(const std::string& path, std::span<const std::byte> head) {
  static constexpr unsigned char hdf5[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  if (head.size() >= 8 && std::memcmp(head.data(), hdf5, 8) == 0)
    fail(path, std::string("is an HDF5 file (Enzo, Chombo, FLASH or other); vl3 does not read HDF5: ") +
                   kAmrFormatsRead + ", and dense grids from raw, NRRD, MetaImage, VTK and DICOM");
  if (lowerExtension(path) == ".hierarchy") refuseKnownUnsupportedFolder(directoryOf(path));
}

Loader* pickLoader(const std::vector<std::unique_ptr<Loader>>& loaders, const std::string& path,
                   const LoadOptions& options) {
  for (const auto& loader : loaders)
    for (const auto& scheme : loader->schemes())
      if (startsWith(path, scheme)) return loader.get();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    for (const auto& loader : loaders)
      if (loader->sniffDirectory(path)) return loader.get();
    refuseKnownUnsupportedFolder(path);
    for (const auto& loader : loaders)
      if (loader->readsDirectories()) return loader.get();
    fail(path,
         "is a directory; no loader reads folders (a DICOM series needs the dicom loader, an AMReX plotfile "
         "the amrex loader)");
  }
  const std::string ext = lowerExtension(path);
  const std::int64_t size = fileSize(path);
  const auto head = readFileBytes(path, 0, std::min<std::int64_t>(size, 512));
  Loader* byMagic = nullptr;
  for (const auto& loader : loaders)
    if (!byMagic && loader->sniff(head)) byMagic = loader.get();
  for (const auto& loader : loaders) {
    const auto exts = loader->extensions();
    if (ext.empty() || std::find(exts.begin(), exts.end(), ext) == exts.end()) continue;
    // A misleading extension: the first bytes say another format, and this one's do not match.
    if (byMagic && byMagic != loader.get() && !loader->sniff(head)) return byMagic;
    return loader.get();
  }
  if (byMagic) return byMagic;
  if (options.dims) {
    for (const auto& loader : loaders)
      if (loader->name() == "raw") return loader.get();
  }
  refuseKnownUnsupportedFile(path, head);
  return nullptr;
}

}  // namespace

std::unique_ptr<Loader> selectLoader(const Registries& registries, const std::string& path,
                                     const LoadOptions& options) {
  if (path.empty()) fail("input", "no input given (use --input FILE or a scene file with \"input\")");
  std::vector<std::unique_ptr<Loader>> loaders;
  for (const auto* entry : registries.loaders.entries()) {
    std::string whyNot;
    if (entry->available(whyNot)) loaders.push_back(entry->factory({}));
  }
  Loader* loader = nullptr;
  if (!options.loader.empty()) {
    for (const auto& candidate : loaders)
      if (candidate->name() == options.loader) loader = candidate.get();
    if (!loader) registries.loaders.resolve(options.loader, "loader");  // throws with the reason
  } else {
    loader = pickLoader(loaders, path, options);
  }
  if (!loader)
    fail(path,
         "unrecognised format: no loader claims this extension or these first bytes; for a raw file give "
         "--dims X,Y,Z and --type (loaders: " +
             registries.loaders.names() + ")");
  for (auto& candidate : loaders)
    if (candidate.get() == loader) return readingSlicesAsSlabs(std::move(candidate));
  return nullptr;
}

Volume loadVolume(const Registries& registries, const std::string& path, const LoadOptions& options) {
  return selectLoader(registries, path, options)->load(path, options);
}

void measureLoad(StageTimer& timer, const std::function<void()>& read) {
  const std::int64_t bytesBefore = bytesReadFromFiles();
  const double secondsBefore = timer.seconds(stage::load);
  {
    auto scope = timer.measure(stage::load);
    read();
  }
  const auto bytes = static_cast<double>(bytesReadFromFiles() - bytesBefore);
  const double seconds = timer.seconds(stage::load) - secondsBefore;
  timer.count("load_bytes", bytes);
  if (bytes > 0 && seconds > 0) timer.count("load_mb_per_s", bytes / seconds / 1e6);
}

Volume Loader::loadRegion(const std::string& path, const LoadOptions& options, const Index3& lo,
                          const Index3& hi) const {
  (void)options;
  (void)lo;
  (void)hi;
  fail(path, "internal: loader '" + name() + "' cannot read a region");
}

}  // namespace vl3
