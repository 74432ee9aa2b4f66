// What each rank encodes of its share of a `vl3 serve` frame (docs/streaming.md): the frame's
// codecs (JPEG for interactive frames; JPEG, PNG or both for stills), cut at its regions (a
// wall's tiles at the frame's size, or the whole frame).
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "vl3/image_pieces.hpp"
#include "vl3/pipeline/frame_loop.hpp"
#include "vl3/serve/jpeg.hpp"

namespace vl3::serve {

struct PieceRequest {
  std::vector<std::string> codecs;  // kCodecJpeg and/or kCodecPng; none: nothing is encoded
  int jpegQuality = 50;
  ChromaSubsampling chroma = ChromaSubsampling::Quarter;
  std::vector<PixelRect> regions;

  nlohmann::json toJson() const;
  static PieceRequest fromJson(const nlohmann::json& json);
};

// The encoder every rank runs: its rows of each region in each codec (PNG as PngRows pieces),
// in bands of rows on `threads` threads (0: every core; JPEG then comes as a piece a band).
ShareEncoder pieceEncoder(const PieceRequest& request, const glm::vec3& background, int threads);
// On rank 0: each region's PngRows pieces joined into that region's PNG; JPEG pieces kept.
std::vector<EncodedPiece> joinRegions(std::vector<EncodedPiece> pieces, const std::vector<PixelRect>& regions);

}  // namespace vl3::serve
