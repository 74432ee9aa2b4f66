// Image storage, blending and PNG output through libpng. PNGs are written
// atomically so that a failed frame never leaves a truncated file behind.
#include "vl3/image.hpp"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <glm/gtc/packing.hpp>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/names.hpp"

namespace vl3 {

void checkImageSize(int width, int height, const std::string& where) {
  if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide)
    fail(where, "image size " + std::to_string(width) + "x" + std::to_string(height) +
                    " is out of range; each side must be between 1 and " + std::to_string(kMaxImageSide));
}

Image::Image(int width, int height) : width_(width), height_(height) {
  checkImageSize(width, height, "image");
  pixels_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), Rgba(0.0f));
}

void Image::clear() { std::fill(pixels_.begin(), pixels_.end(), Rgba(0.0f)); }

void blendUnder(Rgba* accumulated, const Rgba* back, std::size_t count) {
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

namespace {

// A channel in [0, 1] as the nearest of 256 levels.
std::uint8_t toByte(float v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }

}  // namespace

void roundToPrecision(Image& image, PartialPrecision precision) {
  if (precision == PartialPrecision::Float32) return;
  for (Rgba& pixel : image.pixels())
    for (int c = 0; c < 4; ++c) {
      float& v = pixel[c];
      v = precision == PartialPrecision::Half ? glm::unpackHalf1x16(glm::packHalf1x16(v))
                                              : static_cast<float>(toByte(v)) / 255.0f;
    }
}

std::vector<std::uint8_t> toRgba8(const Image& image, const glm::vec3& background) {
  std::vector<std::uint8_t> bytes(image.pixelCount() * 4);
  const auto& pixels = image.pixels();
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const Rgba composed = over(pixels[i], Rgba(background, 1.0f));
    for (int c = 0; c < 3; ++c) bytes[4 * i + static_cast<std::size_t>(c)] = toByte(composed[c]);
    bytes[4 * i + 3] = 255;
  }
  return bytes;
}

namespace {

void appendToBuffer(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + length);
}

void flushNothing(png_structp) {}

}  // namespace

std::vector<std::uint8_t> encodePng(const Image& image, const glm::vec3& background) {
  const auto bytes = toRgba8(image, background);
  std::vector<std::uint8_t> encoded;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    fail("PNG", "cannot initialise libpng");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    fail("PNG", "libpng failed while encoding");
  }
  png_set_write_fn(png, &encoded, appendToBuffer, flushNothing);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width()), static_cast<png_uint_32>(image.height()), 8,
               PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < image.height(); ++y)
    png_write_row(png, bytes.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(image.width()) * 4);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return encoded;
}

void writePng(const Image& image, const std::string& path, const glm::vec3& background) {
  const auto encoded = encodePng(image, background);
  writeFileAtomically(path, [&](std::FILE* file) {
    if (std::fwrite(encoded.data(), 1, encoded.size(), file) != encoded.size()) fail(path, "cannot write the PNG");
  });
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
