// File helpers shared by loaders and writers: whole-file and ranged reads with
// size checks, byte swapping, and atomic writes (temporary name, then rename).
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "vl3/voxel_type.hpp"

namespace vl3 {

std::int64_t fileSize(const std::string& path);  // throws vl3::Error if missing
std::vector<std::byte> readFileBytes(const std::string& path, std::int64_t offset = 0, std::int64_t count = -1);
std::string readTextFile(const std::string& path);
std::string directoryOf(const std::string& path);
std::string joinPath(const std::string& directory, const std::string& name);
std::string lowerExtension(const std::string& path);  // ".nhdr", "" if none
// Header parsing: strip spaces, tabs and carriage returns; split on whitespace.
std::string trim(const std::string& text);
std::vector<std::string> splitWords(const std::string& text);
// A positive integer from the environment variable `name`, or `fallback` when it is
// unset or empty; anything else throws vl3::Error naming the variable.
std::uint64_t positiveEnvironmentValue(const char* name, std::uint64_t fallback = 0);

// Reads exactly `bytes` voxel bytes from the files in order, the first one from
// `offset` (offset -1: the data ends at the end of the file). Each file's size must match;
// `what` names the header that promised the size in error messages.
std::shared_ptr<std::vector<std::byte>> readVoxelFiles(const std::vector<std::string>& files, std::int64_t offset,
                                                       std::int64_t bytes, const std::string& what);
// Inflates zlib or gzip data that must expand to exactly `expected` bytes.
std::shared_ptr<std::vector<std::byte>> inflateExactly(const std::vector<std::byte>& compressed, std::int64_t expected,
                                                       const std::string& what);
// Checks that each file holds its share of `bytes` from its start offset, and returns
// those offsets (the first file from `offset`, -1 meaning "ends at the end of the file").
std::vector<std::int64_t> checkVoxelFiles(const std::vector<std::string>& files, std::int64_t offset,
                                          std::int64_t bytes, const std::string& what);
void swapEndianInPlace(std::vector<std::byte>& bytes, std::size_t elementSize);
void toNativeEndian(std::vector<std::byte>& bytes, VoxelType type, Endian endian);

// Writes through `writer` into a temporary file beside `path`, then renames it, so a
// failure never leaves a half-written file under the final name.
void writeFileAtomically(const std::string& path, const std::function<void(std::FILE*)>& writer);
void writeTextAtomically(const std::string& path, const std::string& text);

}  // namespace vl3
