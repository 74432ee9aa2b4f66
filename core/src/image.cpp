// Image storage, blending, 8-bit conversion and PNG files (encoded in image_pieces.cpp). PNGs
// are written atomically so that a failed frame never leaves a truncated file behind.
#include "vl3/image.hpp"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/names.hpp"
#include "vl3/wire.hpp"
#include "wire_simd.hpp"

namespace vl3 {

void checkImageSize(int width, int height, const std::string& where) {
  if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide)
    fail(where, "image size " + std::to_string(width) + "x" + std::to_string(height) +
                    " is out of range; each side must be between 1 and " + std::to_string(kMaxImageSide));
}

Image::Image(int width, int height, std::pmr::memory_resource* memory)
    : width_(width), height_(height), pixels_(memory) {
  checkImageSize(width, height, "image");
  pixels_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), Rgba(0.0f));
  active_ = {0, 0, width, height};
}

void Image::setActive(const PixelRect& rect, double covered) {
  active_ = intersect(rect, {0, 0, width_, height_});
  covered_ = covered;
}

double Image::transparentShare() const {
  const auto area = static_cast<double>(pixelsIn(active_));
  return covered_ < 0 || area <= 0 ? 0.0 : std::clamp(1.0 - covered_ / area, 0.0, 1.0);
}

void Image::clear() { std::fill(pixels_.begin(), pixels_.end(), Rgba(0.0f)); }

void blendUnder(Rgba* accumulated, const Rgba* back, std::size_t count) {
  if (wire_simd::usable()) return wire_simd::blendUnder(&accumulated[0][0], &back[0][0], count);
  for (std::size_t i = 0; i < count; ++i) accumulated[i] = over(accumulated[i], back[i]);
}

void blendUnder(Image& accumulated, const Image& back) {
  blendUnder(accumulated.pixels().data(), back.pixels().data(), accumulated.pixelCount());
}

const char* partialPrecisionName(PartialPrecision precision) {
  static constexpr NamedValue<PartialPrecision> kNames[] = {
      {PartialPrecision::Float32, "float32"}, {PartialPrecision::Half, "half"}, {PartialPrecision::Byte, "8-bit"}};
  return nameOf(kNames, precision);
}

void roundToPrecision(Image& image, PartialPrecision precision) {
  if (precision == PartialPrecision::Float32) return;
  for (Rgba& pixel : image.pixels())
    for (int c = 0; c < 4; ++c) {
      float& v = pixel[c];
      v = precision == PartialPrecision::Half ? floatFromHalf(halfFromFloat(v))
                                              : static_cast<float>(byteFromChannel(v)) / 255.0f;
    }
}

PixelRect intersect(const PixelRect& a, const PixelRect& b) {
  const PixelRect r{std::max(a.x0, b.x0), std::max(a.y0, b.y0), std::min(a.x1, b.x1), std::min(a.y1, b.y1)};
  return r.empty() ? PixelRect{} : r;
}

PixelRect unite(const PixelRect& a, const PixelRect& b) {
  if (a.empty()) return b.empty() ? PixelRect{} : b;
  if (b.empty()) return a;
  return {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
}

std::size_t pixelsIn(const PixelRect& rect) {
  return rect.empty() ? 0 : static_cast<std::size_t>(rect.width()) * static_cast<std::size_t>(rect.height());
}

void toRgba8(const Rgba* pixels, std::size_t count, const glm::vec3& background, std::uint8_t* out) {
  const Rgba opaque(background, 1.0f);
  for (std::size_t i = 0; i < count; ++i) {
    const Rgba composed = over(pixels[i], opaque);
    for (int c = 0; c < 3; ++c) out[4 * i + static_cast<std::size_t>(c)] = byteFromChannel(composed[c]);
    out[4 * i + 3] = 255;
  }
}

std::vector<std::uint8_t> toRgba8(const Image& image, const glm::vec3& background) {
  std::vector<std::uint8_t> bytes(image.pixelCount() * 4);
  toRgba8(image.pixels().data(), image.pixelCount(), background, bytes.data());
  return bytes;
}

void writePngFile(const std::vector<std::uint8_t>& png, const std::string& path) {
  writeFileAtomically(path, [&](std::FILE* file) {
    if (std::fwrite(png.data(), 1, png.size(), file) != png.size()) fail(path, "cannot write the PNG");
  });
}

void writePng(const Image& image, const std::string& path, const glm::vec3& background) {
  writePngFile(encodePng(image, background), path);
}

std::vector<std::uint8_t> readPngRgba8(const std::string& path, int& width, int& height) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) fail(path, std::string("cannot read PNG: ") + png.message);
  png.format = PNG_FORMAT_RGBA;
  std::vector<std::uint8_t> bytes(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, bytes.data(), 0, nullptr)) {
    png_image_free(&png);
    fail(path, std::string("cannot decode PNG: ") + png.message);
  }
  width = static_cast<int>(png.width);
  height = static_cast<int>(png.height);
  return bytes;
}

}  // namespace vl3
