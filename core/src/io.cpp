// File reading with exact size checks, byte-order conversion and atomic writes.
// Every error names the file and says what size was expected.
#include "vl3/io.hpp"

#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "vl3/error.hpp"

namespace vl3 {
namespace fs = std::filesystem;

namespace {
std::atomic<std::int64_t> bytesRead{0};
}  // namespace

std::int64_t bytesReadFromFiles() { return bytesRead.load(); }
void countBytesRead(std::int64_t bytes) { bytesRead += bytes; }

std::int64_t fileSize(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) fail(path, "file not found");
  if (fs::is_directory(path, ec)) fail(path, "is a directory, expected a file");
  if (!fs::is_regular_file(path, ec)) fail(path, "is not a regular file (a device or a pipe?)");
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
  countBytesRead(count);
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

std::optional<double> parseDouble(const std::string& text) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text[0]))) return std::nullopt;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) return std::nullopt;
  return value;
}

double parseNumberField(const std::string& where, const std::string& field, const std::string& text) {
  const auto value = parseDouble(text);
  if (!value) fail(where, field + ": '" + text + "' is not a number");
  return *value;
}

std::int64_t parseIntegerField(const std::string& where, const std::string& field, const std::string& text,
                               std::int64_t minimum, std::int64_t maximum) {
  const double value = parseNumberField(where, field, text);
  // Compared as doubles before any conversion: a NaN or a huge value never reaches a cast.
  if (!(value >= static_cast<double>(minimum) && value <= static_cast<double>(maximum)) || value != std::floor(value))
    fail(where, field + ": '" + text + "' must be an integer from " + std::to_string(minimum) + " to " +
                    std::to_string(maximum));
  return static_cast<std::int64_t>(value);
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
    countBytesRead(perFile);
  }
  return data;
}

namespace {

// Inflates zlib or gzip data fed in pieces, handing the output to a sink in pieces, so
// neither the whole compressed nor a second uncompressed copy is ever held.
class Inflater {
 public:
  explicit Inflater(std::string what) : what_(std::move(what)) {
    // 15 + 32: accept both zlib and gzip headers.
    if (inflateInit2(&stream_, 15 + 32) != Z_OK) fail(what_, "cannot initialise zlib");
  }
  ~Inflater() { inflateEnd(&stream_); }
  Inflater(const Inflater&) = delete;
  Inflater& operator=(const Inflater&) = delete;

  // Returns true once the compressed stream has ended; input after that end is an error.
  bool feed(std::span<const std::byte> compressed, const ByteSink& sink) {
    // zlib counts in 32 bits; feed in pieces so inputs over 4 GiB work.
    constexpr std::size_t kPiece = std::size_t{1} << 30;
    std::size_t consumed = 0;
    while (consumed < compressed.size()) {
      if (ended_) fail(what_, "unexpected bytes after the end of the compressed data");
      const std::size_t piece = std::min(kPiece, compressed.size() - consumed);
      stream_.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(compressed.data() + consumed));
      stream_.avail_in = static_cast<uInt>(piece);
      while (stream_.avail_in > 0 && !ended_) {
        stream_.next_out = reinterpret_cast<Bytef*>(out_.data());
        stream_.avail_out = static_cast<uInt>(out_.size());
        const int status = inflate(&stream_, Z_NO_FLUSH);
        if (status != Z_OK && status != Z_STREAM_END && status != Z_BUF_ERROR)
          fail(what_, std::string("compressed data is corrupt (zlib: ") + (stream_.msg ? stream_.msg : "error") + ")");
        const std::size_t made = out_.size() - stream_.avail_out;
        produced_ += static_cast<std::int64_t>(made);
        if (made > 0) sink(std::span<const std::byte>(out_.data(), made));
        ended_ = status == Z_STREAM_END;
        if (status == Z_BUF_ERROR && made == 0) break;
      }
      if (ended_ && stream_.avail_in > 0) fail(what_, "unexpected bytes after the end of the compressed data");
      consumed += piece - stream_.avail_in;
      if (stream_.avail_in > 0 && !ended_) fail(what_, "compressed data is corrupt (zlib made no progress)");
    }
    return ended_;
  }
  std::int64_t produced() const { return produced_; }

 private:
  std::string what_;
  z_stream stream_{};
  std::vector<std::byte> out_ = std::vector<std::byte>(std::size_t{1} << 18);
  bool ended_ = false;
  std::int64_t produced_ = 0;
};

}  // namespace

void inflateBlock(std::span<const std::byte> compressed, std::span<std::byte> out, const std::string& what) {
  // Straight into `out`: a block is small and its size known, so no staging buffer.
  z_stream stream{};
  if (inflateInit2(&stream, 15 + 32) != Z_OK) fail(what, "cannot initialise zlib");
  if (compressed.size() > std::numeric_limits<uInt>::max() || out.size() > std::numeric_limits<uInt>::max()) {
    inflateEnd(&stream);
    fail(what, "a compressed block over 4 GiB");
  }
  stream.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(compressed.data()));
  stream.avail_in = static_cast<uInt>(compressed.size());
  stream.next_out = reinterpret_cast<Bytef*>(out.data());
  stream.avail_out = static_cast<uInt>(out.size());
  const int status = inflate(&stream, Z_FINISH);
  const std::size_t produced = out.size() - stream.avail_out;
  const std::string message = stream.msg ? stream.msg : "";
  inflateEnd(&stream);
  if (status == Z_DATA_ERROR || status == Z_MEM_ERROR || status == Z_NEED_DICT)
    fail(what, "compressed data is corrupt (zlib: " + (message.empty() ? "error" : message) + ")");
  if (status != Z_STREAM_END || produced != out.size())
    fail(what, "compressed data expands to " + std::string(status == Z_STREAM_END ? "" : "at least ") +
                   std::to_string(produced) + " bytes, the header says " + std::to_string(out.size()) +
                   (status == Z_STREAM_END ? "" : " (truncated or corrupt)"));
}

void checkCompressedCanHold(std::int64_t compressedBytes, std::int64_t expected, const std::string& what) {
  constexpr std::int64_t kMaxRatio = 1032;
  if (expected / kMaxRatio > compressedBytes + 64)
    fail(what, "the header promises " + std::to_string(expected) + " bytes from " + std::to_string(compressedBytes) +
                   " compressed bytes, more than zlib can expand to (sizes or dimensions are wrong)");
}

std::int64_t bytesInFiles(const std::vector<std::string>& files, std::int64_t offset) {
  std::int64_t total = 0;
  for (std::size_t i = 0; i < files.size(); ++i)
    total += fileSize(files[i]) - (i == 0 ? std::max<std::int64_t>(offset, 0) : 0);
  return total;
}

void inflateFiles(const std::vector<std::string>& files, std::int64_t offset, std::int64_t expected,
                  const ByteSink& sink, const std::string& what) {
  Inflater inflater(what);
  std::vector<std::byte> chunk(
      static_cast<std::size_t>(std::clamp<std::int64_t>(bytesInFiles(files, offset), 1, std::int64_t{1} << 20)));
  bool ended = false;
  for (std::size_t i = 0; i < files.size(); ++i) {
    FileReader reader(files[i]);
    reader.seek(i == 0 ? offset : 0);
    while (std::size_t got = reader.readSome(chunk)) {
      ended = inflater.feed(std::span<const std::byte>(chunk.data(), got), [&](std::span<const std::byte> piece) {
        if (inflater.produced() > expected)
          fail(what, "compressed data expands to more than the " + std::to_string(expected) + " bytes the header says");
        sink(piece);
      });
    }
  }
  if (!ended || inflater.produced() != expected)
    fail(what, "compressed data expands to " + std::string(ended ? "" : "at least ") +
                   std::to_string(inflater.produced()) + " bytes, the header says " + std::to_string(expected) +
                   (ended ? "" : " (truncated or corrupt)"));
}

std::shared_ptr<std::vector<std::byte>> inflateFilesExactly(const std::vector<std::string>& files, std::int64_t offset,
                                                            std::int64_t expected, const std::string& what) {
  checkCompressedCanHold(bytesInFiles(files, offset), expected, what);
  auto out = std::make_shared<std::vector<std::byte>>(static_cast<std::size_t>(expected));
  std::size_t filled = 0;
  inflateFiles(
      files, offset, expected,
      [&](std::span<const std::byte> piece) {
        std::memcpy(out->data() + filled, piece.data(), piece.size());
        filled += piece.size();
      },
      what);
  return out;
}

FileReader::FileReader(const std::string& path)
    : path_(path),
      size_(fileSize(path)),
      in_(path, std::ios::binary),
      // Small files get small buffers: headers are read many times (parse, then load).
      buffer_(static_cast<std::size_t>(std::clamp<std::int64_t>(size_, 1, std::int64_t{1} << 20))) {
  if (!in_) fail(path, std::string("cannot open: ") + std::strerror(errno));
}

bool FileReader::fill() {
  bufferStart_ += static_cast<std::int64_t>(end_);
  next_ = end_ = 0;
  if (bufferStart_ >= size_) return false;
  in_.clear();
  in_.seekg(bufferStart_);
  in_.read(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  end_ = static_cast<std::size_t>(in_.gcount());
  countBytesRead(static_cast<std::int64_t>(end_));
  return end_ > 0;
}

void FileReader::seek(std::int64_t offset) {
  if (offset < 0 || offset > size_)
    fail(path_, "offset " + std::to_string(offset) + " is outside the file (" + std::to_string(size_) + " bytes)");
  if (offset >= bufferStart_ && offset <= bufferStart_ + static_cast<std::int64_t>(end_)) {
    next_ = static_cast<std::size_t>(offset - bufferStart_);
    return;
  }
  bufferStart_ = offset;
  next_ = end_ = 0;
}

bool FileReader::readLine(std::string& line) {
  line.clear();
  bool any = false;
  while (next_ < end_ || fill()) {
    any = true;
    const char* begin = buffer_.data() + next_;
    const auto* newline = static_cast<const char*>(std::memchr(begin, '\n', end_ - next_));
    if (newline) {
      line.append(begin, static_cast<std::size_t>(newline - begin));
      next_ += static_cast<std::size_t>(newline - begin) + 1;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return true;
    }
    line.append(begin, static_cast<std::size_t>(buffer_.data() + end_ - begin));
    next_ = end_;
  }
  return any;
}

bool FileReader::readToken(std::string& token) {
  token.clear();
  auto isSpace = [](char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t' || c == '\f' || c == '\v'; };
  while (next_ < end_ || fill()) {
    const char c = buffer_[next_];
    if (isSpace(c)) {
      if (!token.empty()) return true;
    } else {
      if (token.size() > 4096) fail(path_, "a token of over 4096 characters (binary data where text was expected?)");
      token.push_back(c);
    }
    ++next_;
  }
  return !token.empty();
}

std::size_t FileReader::readSome(std::span<std::byte> out) {
  std::size_t done = 0;
  while (done < out.size() && (next_ < end_ || fill())) {
    const std::size_t take = std::min(out.size() - done, end_ - next_);
    std::memcpy(out.data() + done, buffer_.data() + next_, take);
    next_ += take;
    done += take;
  }
  return done;
}

void FileReader::read(std::span<std::byte> out, const std::string& what) {
  const std::int64_t at = position();
  if (readSome(out) != out.size())
    fail(path_, "file ends at byte " + std::to_string(size_) + " in the middle of " + what + " (" +
                    std::to_string(out.size()) + " bytes from offset " + std::to_string(at) + ")");
}

void FileReader::stream(std::int64_t bytes, const ByteSink& sink, const std::string& what) {
  std::vector<std::byte> chunk(static_cast<std::size_t>(std::clamp<std::int64_t>(bytes, 1, std::int64_t{1} << 20)));
  for (std::int64_t left = bytes; left > 0;) {
    const auto take = static_cast<std::size_t>(std::min<std::int64_t>(left, static_cast<std::int64_t>(chunk.size())));
    read(std::span<std::byte>(chunk.data(), take), what);
    sink(std::span<const std::byte>(chunk.data(), take));
    left -= static_cast<std::int64_t>(take);
  }
}

void FileReader::skip(std::int64_t bytes, const std::string& what) {
  const std::int64_t target = position() + bytes;
  if (bytes < 0 || target > size_)
    fail(path_, "file ends at byte " + std::to_string(size_) + " in the middle of " + what + " (" +
                    std::to_string(bytes) + " bytes from offset " + std::to_string(position()) + ")");
  seek(target);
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
