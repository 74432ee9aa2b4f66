// A frame's pieces, encoded on the rank that composited them (docs/streaming.md): each rank
// turns its rows to 8 bits and compresses them; rank 0 receives bytes only, then assembles one
// PNG from them or sends them on as tiles.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <string>
#include <vector>

#include "vl3/communicator.hpp"
#include "vl3/image.hpp"

namespace vl3 {

// The codecs of a piece. PngRows is a piece of one PNG's compressed scanlines (whole rows),
// which only assemblePng reads; Png and Jpeg pieces are images of their own.
inline constexpr const char* kCodecPngRows = "png-rows";
inline constexpr const char* kCodecPng = "png";
inline constexpr const char* kCodecJpeg = "jpeg";

struct EncodedPiece {
  PixelRect rect;              // where it goes in the frame
  int region = 0;              // which region of the frame it serves (a wall's tile; 0 without a wall)
  std::string codec;           // one of kCodec*
  std::uint32_t adler = 1;     // PngRows: the Adler-32 of its filtered scanlines
  std::uint64_t rawBytes = 0;  // PngRows: the filtered scanlines' length
  std::vector<std::uint8_t> bytes;
};

// The rows of `rect` as PNG scanlines from their 8-bit RGBA (`rgba`: the rect's first pixel,
// rows `stride` bytes apart), filtered without the row above the first (another rank's) and
// deflated as one piece of a PNG's zlib stream. Every PNG vl3 writes is made of these.
EncodedPiece encodePngRows(const std::uint8_t* rgba, std::size_t stride, const PixelRect& rect);
// The PNG file of `region` from PngRows pieces of its full width that cover its rows exactly
// once (any order); throws vl3::Error naming the gap or the overlap otherwise.
std::vector<std::uint8_t> assemblePng(const PixelRect& region, std::vector<EncodedPiece> pieces);

// Pieces as one message, and back: what each rank sends to rank 0. unpackPieces throws
// vl3::Error on a malformed message.
Message packPieces(const std::vector<EncodedPiece>& pieces);
std::vector<EncodedPiece> unpackPieces(const Message& message);

}  // namespace vl3
