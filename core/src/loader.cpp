// Loader selection: a forced name, then a scheme prefix, then the extension, then
// the file's magic bytes, and raw data when --dims describes it.
#include <algorithm>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/registry.hpp"

namespace vl3 {
namespace {

bool startsWith(const std::string& text, const std::string& prefix) { return text.rfind(prefix, 0) == 0; }

const Loader* pickLoader(const std::vector<std::unique_ptr<Loader>>& loaders, const std::string& path,
                         const LoadOptions& options) {
  for (const auto& loader : loaders)
    for (const auto& scheme : loader->schemes())
      if (startsWith(path, scheme)) return loader.get();
  const std::string ext = lowerExtension(path);
  for (const auto& loader : loaders) {
    const auto exts = loader->extensions();
    if (!ext.empty() && std::find(exts.begin(), exts.end(), ext) != exts.end()) return loader.get();
  }
  const std::int64_t size = fileSize(path);
  const auto head = readFileBytes(path, 0, std::min<std::int64_t>(size, 512));
  for (const auto& loader : loaders)
    if (loader->sniff(head)) return loader.get();
  if (options.dims) {
    for (const auto& loader : loaders)
      if (loader->name() == "raw") return loader.get();
  }
  return nullptr;
}

}  // namespace

Volume loadVolume(const Registries& registries, const std::string& path, const LoadOptions& options) {
  if (path.empty()) fail("input", "no input given (use --input FILE or a scene file with \"input\")");
  std::vector<std::unique_ptr<Loader>> loaders;
  for (const auto* entry : registries.loaders.entries()) {
    std::string whyNot;
    if (entry->available(whyNot)) loaders.push_back(entry->factory());
  }
  const Loader* loader = nullptr;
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
  return loader->load(path, options);
}

}  // namespace vl3
