// File helpers shared by loaders and writers: whole-file and ranged reads with
// size checks, byte swapping, and atomic writes (temporary name, then rename).
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "vl3/voxel_type.hpp"

namespace vl3 {

// Throws vl3::Error if missing, a directory or not a regular file (a device, a pipe).
std::int64_t fileSize(const std::string& path);
std::vector<std::byte> readFileBytes(const std::string& path, std::int64_t offset = 0, std::int64_t count = -1);
std::string readTextFile(const std::string& path);
std::string directoryOf(const std::string& path);
std::string joinPath(const std::string& directory, const std::string& name);
std::string lowerExtension(const std::string& path);  // ".nhdr", "" if none
// Header parsing: strip spaces, tabs and carriage returns; split on whitespace.
std::string trim(const std::string& text);
std::vector<std::string> splitWords(const std::string& text);
// The whole of `text` as a number ("nan" and "inf" included), or nothing.
std::optional<double> parseDouble(const std::string& text);
// The whole of `text` as a number, else vl3::Error "<where>: <field>: 'text' is not a number".
double parseNumberField(const std::string& where, const std::string& field, const std::string& text);
// The whole of `text` as an integer in [minimum, maximum], else vl3::Error naming the field.
std::int64_t parseIntegerField(const std::string& where, const std::string& field, const std::string& text,
                               std::int64_t minimum, std::int64_t maximum);
// A positive integer from the environment variable `name`, or `fallback` when it is
// unset or empty; anything else throws vl3::Error naming the variable.
std::uint64_t positiveEnvironmentValue(const char* name, std::uint64_t fallback = 0);

// Reads exactly `bytes` voxel bytes from the files in order, the first one from
// `offset` (offset -1: the data ends at the end of the file). Each file's size must match;
// `what` names the header that promised the size in error messages.
std::shared_ptr<std::vector<std::byte>> readVoxelFiles(const std::vector<std::string>& files, std::int64_t offset,
                                                       std::int64_t bytes, const std::string& what);
// Checks that each file holds its share of `bytes` from its start offset, and returns
// those offsets (the first file from `offset`, -1 meaning "ends at the end of the file").
std::vector<std::int64_t> checkVoxelFiles(const std::vector<std::string>& files, std::int64_t offset,
                                          std::int64_t bytes, const std::string& what);
// Receives data a piece at a time (decompressed output, chunks of a file).
using ByteSink = std::function<void(std::span<const std::byte>)>;
// Inflates the files one after another (the first from `offset`), read a chunk at a time,
// into `sink`; the output must come to exactly `expected` bytes.
void inflateFiles(const std::vector<std::string>& files, std::int64_t offset, std::int64_t expected,
                  const ByteSink& sink, const std::string& what);
std::shared_ptr<std::vector<std::byte>> inflateFilesExactly(const std::vector<std::string>& files, std::int64_t offset,
                                                            std::int64_t expected, const std::string& what);
// zlib cannot expand data more than about 1032 times: a header that promises more than
// that from `compressedBytes` is wrong, and is refused before anything is allocated.
void checkCompressedCanHold(std::int64_t compressedBytes, std::int64_t expected, const std::string& what);
// The bytes of the files from `offset` on (the first file) and whole (the rest).
std::int64_t bytesInFiles(const std::vector<std::string>& files, std::int64_t offset);
// One complete zlib stream that must expand to exactly out.size() bytes.
void inflateBlock(std::span<const std::byte> compressed, std::span<std::byte> out, const std::string& what);

// Buffered sequential reading of one file: lines and tokens for text headers, exact byte
// counts for payloads; every short read names the file and what was being read.
class FileReader {
 public:
  explicit FileReader(const std::string& path);
  const std::string& path() const { return path_; }
  std::int64_t size() const { return size_; }
  std::int64_t position() const { return bufferStart_ + static_cast<std::int64_t>(next_); }
  void seek(std::int64_t offset);
  // The next line without its end ('\n', '\r\n'); false at the end of the file.
  bool readLine(std::string& line);
  // The next run of non-space characters; false at the end of the file.
  bool readToken(std::string& token);
  void read(std::span<std::byte> out, const std::string& what);
  std::size_t readSome(std::span<std::byte> out);
  // The next byte; false at the end of the file.
  bool readChar(char& c) {
    if (next_ >= end_ && !fill()) return false;
    c = buffer_[next_++];
    return true;
  }
  void skip(std::int64_t bytes, const std::string& what);
  // The next `bytes` bytes handed to `sink` a chunk at a time.
  void stream(std::int64_t bytes, const std::function<void(std::span<const std::byte>)>& sink, const std::string& what);

 private:
  bool fill();
  std::string path_;
  std::int64_t size_ = 0;
  std::ifstream in_;
  std::vector<char> buffer_;
  std::int64_t bufferStart_ = 0;
  std::size_t next_ = 0, end_ = 0;
};

// Bytes this process has read from volume files so far; the load stage reports its
// throughput from the difference. Readers outside io.cpp (libraries) add theirs.
std::int64_t bytesReadFromFiles();
void countBytesRead(std::int64_t bytes);

void swapEndianInPlace(std::vector<std::byte>& bytes, std::size_t elementSize);
void toNativeEndian(std::vector<std::byte>& bytes, VoxelType type, Endian endian);

// Writes through `writer` into a temporary file beside `path`, then renames it, so a
// failure never leaves a half-written file under the final name.
void writeFileAtomically(const std::string& path, const std::function<void(std::FILE*)>& writer);
void writeTextAtomically(const std::string& path, const std::string& text);

}  // namespace vl3
