// Premultiplied float RGBA images and the one front-to-back "over" that every
// renderer and compositor uses. 8-bit values appear only when a file is written.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <memory_resource>
#include <string>
#include <vector>

namespace vl3 {

using Rgba = glm::vec4;  // premultiplied colour, alpha in w
// An image's pixels, from a memory resource: the heap, or memory other ranks of the node read in
// place (Communicator::shareMemory).
using Pixels = std::pmr::vector<Rgba>;

// front over back, both premultiplied.
inline Rgba over(const Rgba& front, const Rgba& back) { return front + (1.0f - front.a) * back; }

// Pixels [x0, x1) x [y0, y1) of an image.
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  bool operator==(const PixelRect&) const = default;
};
PixelRect intersect(const PixelRect& a, const PixelRect& b);
// The smallest rectangle holding both (an empty one adds nothing).
PixelRect unite(const PixelRect& a, const PixelRect& b);
// Its pixels (0 when empty).
std::size_t pixelsIn(const PixelRect& rect);

class Image {
 public:
  Image() = default;
  // Validates 1..32768 per side, throws vl3::Error; the pixels come from `memory`.
  Image(int width, int height, std::pmr::memory_resource* memory = std::pmr::get_default_resource());

  int width() const { return width_; }
  int height() const { return height_; }
  std::size_t pixelCount() const { return pixels_.size(); }
  Rgba& at(int x, int y) { return pixels_[static_cast<std::size_t>(y) * width_ + x]; }
  const Rgba& at(int x, int y) const { return pixels_[static_cast<std::size_t>(y) * width_ + x]; }
  Pixels& pixels() { return pixels_; }
  const Pixels& pixels() const { return pixels_; }
  void clear();
  // Every pixel outside this rectangle is transparent: a renderer that knows where its block
  // can reach says so, and compositors send only what lies inside. The whole image unless set.
  const PixelRect& active() const { return active_; }
  // Clipped to the image. `covered`: how many of its pixels are not transparent, when known.
  void setActive(const PixelRect& rect, double covered = -1);
  // The share of the active rectangle that is transparent (0 when not known): what run-length
  // encoding would save (--compress).
  double transparentShare() const;

 private:
  int width_ = 0;
  int height_ = 0;
  Pixels pixels_;
  PixelRect active_;
  double covered_ = -1;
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
// The same for `count` pixels, written to `out` (4 bytes a pixel).
void toRgba8(const Rgba* pixels, std::size_t count, const glm::vec3& background, std::uint8_t* out);

// The PNG file's bytes (RGBA, 8 bits a channel), as writePng writes them (image_pieces.cpp).
std::vector<std::uint8_t> encodePng(const Image& image, const glm::vec3& background);
// Writes a PNG atomically (temporary name, then rename); throws vl3::Error on failure.
void writePng(const Image& image, const std::string& path, const glm::vec3& background);
// Writes a PNG file's bytes (encodePng's, assemblePng's) the same way.
void writePngFile(const std::vector<std::uint8_t>& png, const std::string& path);
std::vector<std::uint8_t> readPngRgba8(const std::string& path, int& width, int& height);

}  // namespace vl3
