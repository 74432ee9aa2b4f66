// JPEG through TurboJPEG: interactive frames at quality ~50 with 4:2:0 chroma, stills at 90
// with 4:4:4 (docs/streaming.md).
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace vl3::serve {

enum class ChromaSubsampling { Quarter /* 4:2:0 */, Full /* 4:4:4 */ };

// One encoder per thread (a TurboJPEG handle is not shared between threads).
class JpegEncoder {
 public:
  JpegEncoder();
  ~JpegEncoder();
  JpegEncoder(const JpegEncoder&) = delete;
  JpegEncoder& operator=(const JpegEncoder&) = delete;
  // 8-bit RGBA rows `stride` bytes apart (0: packed), top row first (alpha is ignored).
  std::vector<std::uint8_t> encode(const std::uint8_t* rgba, int width, int height, int quality,
                                   ChromaSubsampling chroma, std::size_t stride = 0);

 private:
  void* handle_;
};

// For tests and clients: the JPEG's pixels as 8-bit RGBA; throws vl3::Error when not a JPEG.
std::vector<std::uint8_t> decodeJpeg(const std::vector<std::uint8_t>& jpeg, int& width, int& height);

}  // namespace vl3::serve
