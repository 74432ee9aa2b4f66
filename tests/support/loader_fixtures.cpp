// Fixture writing and volume comparison for the loader tests.
#include "loader_fixtures.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "vl3/error.hpp"

namespace vl3::test {

Volume load(const std::string& path, const LoadOptions& options) {
  return loadVolume(builtinRegistries(), path, options);
}

std::string loadError(const std::string& path, const LoadOptions& options) {
  try {
    load(path, options);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

Volume loadArray(const std::string& path, const std::string& array) {
  LoadOptions options;
  options.array = array;
  return load(path, options);
}

void expectTruncationsRefused(const std::string& file, const std::string& input, const std::string& array) {
  const std::string whole = readWhole(file);
  for (double fraction : {0.0, 0.01, 0.25, 0.5, 0.75, 0.97}) {
    writeFile(file, whole.substr(0, static_cast<std::size_t>(fraction * static_cast<double>(whole.size()))));
    expectErrorMentioning([&] { loadArray(input, array); },
                          {std::filesystem::path(input).parent_path().filename().string()});
  }
  writeFile(file, whole);
  EXPECT_NO_THROW(loadArray(input, array));
}

FileDescription describeFile(const std::string& path) {
  return selectLoader(builtinRegistries(), path, {})->describe(path, {});
}

bool notesMention(const FileDescription& description, const std::string& words) {
  for (const auto& note : description.notes)
    if (note.find(words) != std::string::npos) return true;
  return false;
}

std::string copyOf(const std::string& relative, const std::string& name) {
  namespace fs = std::filesystem;
  const std::string to = temporaryPath(name);
  fs::remove_all(to);
  fs::copy(sharedData(relative), to, fs::copy_options::recursive);
  fs::permissions(to, fs::perms::owner_write, fs::perm_options::add);
  if (fs::is_directory(to))
    for (const auto& entry : fs::recursive_directory_iterator(to))
      fs::permissions(entry.path(), fs::perms::owner_write, fs::perm_options::add);
  return to;
}

void replaceInFile(const std::string& path, const std::string& from, const std::string& to) {
  std::string text = readWhole(path);
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  writeFile(path, text);
}

std::string edited(const std::string& source, const std::string& name, const std::string& from, const std::string& to) {
  std::string text = readWhole(source);
  EXPECT_NE(text.find(from), std::string::npos) << "'" << from << "' in " << source;
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  const std::string path = temporaryPath(name);
  writeFile(path, text);
  return path;
}

void expectLoadErrorMentions(const std::string& path, const std::vector<std::string>& words,
                             const LoadOptions& options) {
  const std::string message = loadError(path, options);
  ASSERT_NE(message, "") << path << " loaded";
  EXPECT_NE(message.find(std::filesystem::path(path).filename().string()), std::string::npos) << message;
  for (const auto& word : words) EXPECT_NE(message.find(word), std::string::npos) << "'" << word << "' in " << message;
}

void writeFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

std::string readWhole(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string base64(const std::string& bytes) {
  static const char* const table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    std::uint32_t bits = 0;
    for (std::size_t k = 0; k < 3; ++k) bits = (bits << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    for (std::size_t k = 0; k < 4; ++k) out.push_back(k <= n ? table[(bits >> (18 - 6 * k)) & 63] : '=');
  }
  return out;
}

std::string zlibCompress(const std::string& bytes) {
  uLongf size = compressBound(static_cast<uLong>(bytes.size()));
  std::string out(size, '\0');
  EXPECT_EQ(compress(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(bytes.data()),
                     static_cast<uLong>(bytes.size())),
            Z_OK);
  out.resize(size);
  return out;
}

template <class T>
std::string packed(const std::vector<double>& values, bool bigEndian) {
  std::string out;
  for (double v : values) {
    const T t = static_cast<T>(v);
    char bytes[sizeof(T)];
    std::memcpy(bytes, &t, sizeof(T));
    if (bigEndian) std::reverse(bytes, bytes + sizeof(T));
    out.append(bytes, sizeof(T));
  }
  return out;
}
template std::string packed<std::uint8_t>(const std::vector<double>&, bool);
template std::string packed<std::int16_t>(const std::vector<double>&, bool);
template std::string packed<std::uint16_t>(const std::vector<double>&, bool);
template std::string packed<float>(const std::vector<double>&, bool);
template std::string packed<double>(const std::vector<double>&, bool);
template std::string packed<std::int64_t>(const std::vector<double>&, bool);
template std::string packed<std::uint32_t>(const std::vector<double>&, bool);
template std::string packed<std::uint64_t>(const std::vector<double>&, bool);

std::vector<double> allValues(const Volume& v) {
  std::vector<double> values;
  values.reserve(static_cast<std::size_t>(v.voxelCount()));
  for (std::int64_t z = 0; z < v.dims().z; ++z)
    for (std::int64_t y = 0; y < v.dims().y; ++y)
      for (std::int64_t x = 0; x < v.dims().x; ++x) values.push_back(v.value(x, y, z));
  return values;
}

void expectSameVolume(const Volume& a, const Volume& b, double tolerance) {
  ASSERT_EQ(a.dims(), b.dims());
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(a.geometry().spacing[i], b.geometry().spacing[i], 1e-9) << "spacing axis " << i;
    EXPECT_NEAR(a.geometry().origin[i], b.geometry().origin[i], 1e-9) << "origin axis " << i;
  }
  const auto va = allValues(a), vb = allValues(b);
  std::int64_t differ = 0;
  for (std::size_t i = 0; i < va.size(); ++i)
    if (!(std::abs(va[i] - vb[i]) <= tolerance) && !(std::isnan(va[i]) && std::isnan(vb[i]))) ++differ;
  EXPECT_EQ(differ, 0) << "voxels that differ";
}

namespace {

// A flat image (one sample thick on some axis) has no depth to ray cast through; the same
// values repeated on a second layer give it one, so two reads can still be compared as renders.
Volume thickened(const Volume& v) {
  Geometry g = v.geometry();
  for (int a = 0; a < 3; ++a) g.dims[a] = std::max<std::int64_t>(2, g.dims[a]);
  if (g.dims == v.dims()) return v;
  Volume out(g, v.type());
  for (std::int64_t z = 0; z < g.dims.z; ++z)
    for (std::int64_t y = 0; y < g.dims.y; ++y)
      for (std::int64_t x = 0; x < g.dims.x; ++x)
        out.setValue(x, y, z,
                     v.value(std::min(x, v.dims().x - 1), std::min(y, v.dims().y - 1), std::min(z, v.dims().z - 1)));
  return out;
}

}  // namespace

void expectSameRender(const Volume& flatA, const Volume& flatB) {
  const Volume a = thickened(flatA), b = thickened(flatB);
  const ValueRange range = computeRange(a);
  const auto tf = TransferFunction::ramp(range.min, range.max);
  Camera camera = standardCameras(a.geometry()).front().camera;
  const Image ia = renderVolume("reference", a, camera, tf, 48, 40);
  const Image ib = renderVolume("reference", b, camera, tf, 48, 40);
  EXPECT_EQ(compareImages(ia, ib).maxAbsFloat, 0.0);
  // Two empty images would agree whatever was loaded.
  double opacity = 0.0;
  for (const auto& pixel : ia.pixels()) opacity += pixel.a;
  EXPECT_GT(opacity, 1.0) << "the render shows the volume";
}

std::vector<double> fixtureValues(const Index3& dims) {
  std::vector<double> values;
  for (std::int64_t z = 0; z < dims.z; ++z)
    for (std::int64_t y = 0; y < dims.y; ++y)
      for (std::int64_t x = 0; x < dims.x; ++x)
        values.push_back(
            std::floor(125.0 + 125.0 * std::sin(0.7 * static_cast<double>(x) + 0.3 * static_cast<double>(y)) *
                                   std::cos(0.5 * static_cast<double>(z))));
  return values;
}

}  // namespace vl3::test
