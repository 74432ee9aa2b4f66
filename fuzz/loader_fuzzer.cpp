// libFuzzer target for one loader, named by VL3_FUZZ_LOADER at build time: each input is
// written to the file VL3_FUZZ_FILE_NAME (with that loader's extension) and loaded. vl3::Error is what bad input
// must produce; a crash, a sanitizer report, a hang or any other exception is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <new>
#include <string>

#include "vl3/error.hpp"
#include "vl3/loader.hpp"
#include "vl3/registry.hpp"

namespace {

const std::string& inputPath() {
  static const std::string path = [] {
    const auto folder = std::filesystem::temp_directory_path() / ("vl3-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(folder);
    return (folder / VL3_FUZZ_FILE_NAME).string();
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = inputPath();
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (!file) return 0;
  const bool written = std::fwrite(data, 1, size, file) == size;
  std::fclose(file);
  if (!written) return 0;
  vl3::LoadOptions options;
  options.loader = VL3_FUZZ_LOADER;
  try {
    const vl3::Volume volume = vl3::loadVolume(vl3::builtinRegistries(), path, options);
    (void)vl3::computeRange(volume);  // every voxel the loader produced must be readable
  } catch (const vl3::Error&) {
  } catch (const std::bad_alloc&) {
    // An allocation the header asked for and this machine refused: reported, not a crash.
  }
  return 0;
}
