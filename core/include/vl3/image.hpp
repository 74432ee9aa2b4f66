// Premultiplied float RGBA images and the one front-to-back "over" that every
// renderer and compositor uses. 8-bit values appear only when a file is written.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <string>
#include <vector>

namespace vl3 {

using Rgba = glm::vec4;  // premultiplied colour, alpha in w

// front over back, both premultiplied.
inline Rgba over(const Rgba& front, const Rgba& back) { return front + (1.0f - front.a) * back; }

class Image {
 public:
  Image() = default;
  Image(int width, int height);  // validates 1..32768 per side, throws vl3::Error

  int width() const { return width_; }
  int height() const { return height_; }
  std::size_t pixelCount() const { return pixels_.size(); }
  Rgba& at(int x, int y) { return pixels_[static_cast<std::size_t>(y) * width_ + x]; }
  const Rgba& at(int x, int y) const { return pixels_[static_cast<std::size_t>(y) * width_ + x]; }
  std::vector<Rgba>& pixels() { return pixels_; }
  const std::vector<Rgba>& pixels() const { return pixels_; }
  void clear();

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<Rgba> pixels_;
};

inline constexpr int kMaxImageSide = 32768;
// Throws vl3::Error naming `where` unless 1 <= side <= kMaxImageSide.
void checkImageSize(int width, int height, const std::string& where);

// accumulated = accumulated over back, pixel by pixel (images of equal size).
void blendUnder(Image& accumulated, const Image& back);
void blendUnder(Rgba* accumulated, const Rgba* back, std::size_t count);

// The precision partial images travel in to the compositor: rounding each channel to it
// shows what a narrower wire format costs in accuracy (vl3 bench accuracy).
enum class PartialPrecision { Float32, Half, Byte };
const char* partialPrecisionName(PartialPrecision precision);
// Rounds every channel as that format would store it (half: IEEE binary16; byte: k / 255).
void roundToPrecision(Image& image, PartialPrecision precision);

// 8-bit straight-alpha RGBA of the image composited over an opaque background.
std::vector<std::uint8_t> toRgba8(const Image& image, const glm::vec3& background);

// The PNG file's bytes (RGBA, 8 bits a channel), as writePng writes them.
std::vector<std::uint8_t> encodePng(const Image& image, const glm::vec3& background);
// Writes a PNG atomically (temporary name, then rename); throws vl3::Error on failure.
void writePng(const Image& image, const std::string& path, const glm::vec3& background);
std::vector<std::uint8_t> readPngRgba8(const std::string& path, int& width, int& height);

}  // namespace vl3
