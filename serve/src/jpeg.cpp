// TurboJPEG's compressor and decompressor behind vl3's errors.
#include "vl3/serve/jpeg.hpp"

#include <turbojpeg.h>

#include <string>

#include "vl3/error.hpp"

namespace vl3::serve {

JpegEncoder::JpegEncoder() : handle_(tjInitCompress()) {
  if (!handle_) fail("JPEG", std::string("cannot start TurboJPEG: ") + tjGetErrorStr());
}

JpegEncoder::~JpegEncoder() { tjDestroy(handle_); }

std::vector<std::uint8_t> JpegEncoder::encode(const std::uint8_t* rgba, int width, int height, int quality,
                                              ChromaSubsampling chroma, std::size_t stride) {
  unsigned char* out = nullptr;
  unsigned long size = 0;
  const int sampling = chroma == ChromaSubsampling::Quarter ? TJSAMP_420 : TJSAMP_444;
  if (tjCompress2(handle_, rgba, width, static_cast<int>(stride), height, TJPF_RGBA, &out, &size, sampling, quality,
                  TJFLAG_FASTDCT) != 0) {
    tjFree(out);
    fail("JPEG", std::string("cannot encode: ") + tjGetErrorStr2(handle_));
  }
  std::vector<std::uint8_t> bytes(out, out + size);
  tjFree(out);
  return bytes;
}

std::vector<std::uint8_t> decodeJpeg(const std::vector<std::uint8_t>& jpeg, int& width, int& height) {
  tjhandle handle = tjInitDecompress();
  if (!handle) fail("JPEG", std::string("cannot start TurboJPEG: ") + tjGetErrorStr());
  int subsampling = 0, colourspace = 0;
  auto* data = const_cast<unsigned char*>(jpeg.data());
  const auto size = static_cast<unsigned long>(jpeg.size());
  if (tjDecompressHeader3(handle, data, size, &width, &height, &subsampling, &colourspace) != 0) {
    const std::string why = tjGetErrorStr2(handle);
    tjDestroy(handle);
    fail("JPEG", "not a JPEG: " + why);
  }
  std::vector<std::uint8_t> rgba(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4);
  const int status = tjDecompress2(handle, data, size, rgba.data(), width, 0, height, TJPF_RGBA, 0);
  const std::string why = status != 0 ? tjGetErrorStr2(handle) : "";
  tjDestroy(handle);
  if (status != 0) fail("JPEG", "cannot decode: " + why);
  return rgba;
}

}  // namespace vl3::serve
