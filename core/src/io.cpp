// File reading with exact size checks, byte-order conversion and atomic writes.
// Every error names the file and says what size was expected.
#include "vl3/io.hpp"

#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "vl3/error.hpp"

namespace vl3 {
namespace fs = std::filesystem;

std::int64_t fileSize(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) fail(path, "file not found");
  if (fs::is_directory(path, ec)) fail(path, "is a directory, expected a file");
  const auto size = fs::file_size(path, ec);
  if (ec) fail(path, "cannot read file size: " + ec.message());
  return static_cast<std::int64_t>(size);
}

std::vector<std::byte> readFileBytes(const std::string& path, std::int64_t offset, std::int64_t count) {
  const std::int64_t size = fileSize(path);
  if (count < 0) count = size - offset;
  if (offset < 0 || count < 0 || offset + count > size)
    fail(path, "file has " + std::to_string(size) + " bytes, cannot read " + std::to_string(count) +
                   " bytes from offset " + std::to_string(offset));
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, std::string("cannot open: ") + std::strerror(errno));
  std::vector<std::byte> bytes(static_cast<std::size_t>(count));
  in.seekg(offset);
  in.read(reinterpret_cast<char*>(bytes.data()), count);
  if (in.gcount() != count) fail(path, "short read");
  return bytes;
}

std::string readTextFile(const std::string& path) {
  const auto bytes = readFileBytes(path);
  return std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

std::string directoryOf(const std::string& path) { return fs::path(path).parent_path().string(); }

std::string joinPath(const std::string& directory, const std::string& name) {
  if (directory.empty() || fs::path(name).is_absolute()) return name;
  return (fs::path(directory) / name).string();
}

std::string lowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

std::string trim(const std::string& text) {
  const auto begin = text.find_first_not_of(" \t\r");
  const auto end = text.find_last_not_of(" \t\r");
  return begin == std::string::npos ? "" : text.substr(begin, end - begin + 1);
}

std::vector<std::string> splitWords(const std::string& text) {
  std::vector<std::string> words;
  std::istringstream in(text);
  for (std::string word; in >> word;) words.push_back(word);
  return words;
}

std::vector<std::int64_t> checkVoxelFiles(const std::vector<std::string>& files, std::int64_t offset,
                                          std::int64_t bytes, const std::string& what) {
  if (files.empty()) fail(what, "names no data file");
  const std::int64_t perFile = bytes / static_cast<std::int64_t>(files.size());
  if (perFile * static_cast<std::int64_t>(files.size()) != bytes)
    fail(what, std::to_string(bytes) + " bytes of voxels do not split evenly over " + std::to_string(files.size()) +
                   " data files");
  std::vector<std::int64_t> starts;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::string& file = files[i];
    std::int64_t size = 0;
    try {
      size = fileSize(file);
    } catch (const Error& e) {
      fail(what, std::string("data file: ") + e.what());
    }
    std::int64_t start = i == 0 ? offset : 0;
    if (start < 0) start = size - perFile;  // data at the end of the file
    if (size - start != perFile)
      fail(file, "holds " + std::to_string(size - start) + " bytes of voxel data" +
                     (start > 0 ? " after skipping " + std::to_string(start) + " bytes" : "") + ", but " + what +
                     " says " + std::to_string(perFile) + " (" +
                     (size - start < perFile ? "file too short" : "file too long") + ")");
    starts.push_back(start);
  }
  return starts;
}

std::shared_ptr<std::vector<std::byte>> readVoxelFiles(const std::vector<std::string>& files, std::int64_t offset,
                                                       std::int64_t bytes, const std::string& what) {
  const auto starts = checkVoxelFiles(files, offset, bytes, what);
  auto data = std::make_shared<std::vector<std::byte>>(static_cast<std::size_t>(bytes));
  const std::int64_t perFile = bytes / static_cast<std::int64_t>(files.size());
  for (std::size_t i = 0; i < files.size(); ++i) {
    std::ifstream in(files[i], std::ios::binary);
    in.seekg(starts[i]);
    in.read(reinterpret_cast<char*>(data->data() + static_cast<std::int64_t>(i) * perFile), perFile);
    if (in.gcount() != perFile) fail(files[i], "short read");
  }
  return data;
}

std::shared_ptr<std::vector<std::byte>> inflateExactly(const std::vector<std::byte>& compressed, std::int64_t expected,
                                                       const std::string& what) {
  auto out = std::make_shared<std::vector<std::byte>>(static_cast<std::size_t>(expected));
  z_stream stream{};
  if (inflateInit2(&stream, 15 + 32) != Z_OK) fail(what, "cannot initialise zlib");
  stream.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(compressed.data()));
  std::size_t consumed = 0, produced = 0;
  int status = Z_OK;
  // zlib counts in 32 bits; feed and drain in chunks so volumes over 4 GiB work.
  constexpr std::size_t kChunk = std::size_t{1} << 30;
  while (status != Z_STREAM_END) {
    if (stream.avail_in == 0 && consumed < compressed.size()) {
      stream.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(compressed.data() + consumed));
      stream.avail_in = static_cast<uInt>(std::min(kChunk, compressed.size() - consumed));
      consumed += stream.avail_in;
    }
    if (produced == out->size()) break;
    stream.next_out = reinterpret_cast<Bytef*>(out->data() + produced);
    stream.avail_out = static_cast<uInt>(std::min(kChunk, out->size() - produced));
    const uInt before = stream.avail_out;
    status = inflate(&stream, Z_NO_FLUSH);
    produced += before - stream.avail_out;
    if (status != Z_OK && status != Z_STREAM_END) {
      inflateEnd(&stream);
      fail(what,
           std::string("compressed data is corrupt or truncated (zlib: ") + (stream.msg ? stream.msg : "error") + ")");
    }
    if (status == Z_OK && stream.avail_in == 0 && consumed == compressed.size() && before == stream.avail_out) break;
  }
  inflateEnd(&stream);
  if (produced != out->size() || status != Z_STREAM_END)
    fail(what, "compressed data expands to " + std::string(status == Z_STREAM_END ? "" : "at least ") +
                   std::to_string(produced) + " bytes, the header says " + std::to_string(expected));
  return out;
}

void swapEndianInPlace(std::vector<std::byte>& bytes, std::size_t elementSize) {
  if (elementSize <= 1) return;
  for (std::size_t i = 0; i + elementSize <= bytes.size(); i += elementSize)
    std::reverse(bytes.begin() + static_cast<std::ptrdiff_t>(i),
                 bytes.begin() + static_cast<std::ptrdiff_t>(i + elementSize));
}

void toNativeEndian(std::vector<std::byte>& bytes, VoxelType type, Endian endian) {
  if (endian != nativeEndian()) swapEndianInPlace(bytes, voxelSize(type));
}

void writeFileAtomically(const std::string& path, const std::function<void(std::FILE*)>& writer) {
  const fs::path target(path);
  if (target.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(target.parent_path(), ec);
    if (ec) fail(path, "cannot create folder " + target.parent_path().string() + ": " + ec.message());
  }
  const std::string temporary = path + ".tmp." + std::to_string(::getpid());
  std::FILE* file = std::fopen(temporary.c_str(), "wb");
  if (!file) fail(path, std::string("cannot open for writing: ") + std::strerror(errno));
  try {
    writer(file);
  } catch (...) {
    std::fclose(file);
    std::remove(temporary.c_str());
    throw;
  }
  const bool flushed = std::fflush(file) == 0;
  const bool closed = std::fclose(file) == 0;
  if (!flushed || !closed) {
    std::remove(temporary.c_str());
    fail(path, "write failed (disk full?)");
  }
  std::error_code ec;
  fs::rename(temporary, target, ec);
  if (ec) {
    std::remove(temporary.c_str());
    fail(path, "cannot move the finished file into place: " + ec.message());
  }
}

void writeTextAtomically(const std::string& path, const std::string& text) {
  writeFileAtomically(path, [&](std::FILE* file) {
    if (std::fwrite(text.data(), 1, text.size(), file) != text.size()) fail(path, "write failed");
  });
}

std::uint64_t positiveEnvironmentValue(const char* name, std::uint64_t fallback) {
  const char* text = std::getenv(name);
  if (!text || !*text) return fallback;
  char* end = nullptr;
  const unsigned long long value = std::strtoull(text, &end, 10);
  if (*end != '\0' || value == 0) fail(name, std::string("expected a positive integer, got '") + text + "'");
  return value;
}

}  // namespace vl3
