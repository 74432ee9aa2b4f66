// A share's pieces for the server: 8-bit rows once, then each region in each codec; rank 0 joins
// the PNG rows of a region into one file and leaves JPEG pieces as the browser draws them.
#include "vl3/serve/frame_pieces.hpp"

#include <map>

#include "vl3/error.hpp"

namespace vl3::serve {

nlohmann::json PieceRequest::toJson() const {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& r : regions) list.push_back({r.x0, r.y0, r.x1, r.y1});
  return {{"codecs", codecs},
          {"jpeg_quality", jpegQuality},
          {"chroma", chroma == ChromaSubsampling::Full ? "444" : "420"},
          {"regions", list}};
}

PieceRequest PieceRequest::fromJson(const nlohmann::json& json) {
  PieceRequest request;
  request.codecs = json.at("codecs").get<std::vector<std::string>>();
  request.jpegQuality = json.at("jpeg_quality").get<int>();
  request.chroma = json.at("chroma").get<std::string>() == "444" ? ChromaSubsampling::Full : ChromaSubsampling::Quarter;
  for (const auto& r : json.at("regions"))
    request.regions.push_back({r.at(0).get<int>(), r.at(1).get<int>(), r.at(2).get<int>(), r.at(3).get<int>()});
  return request;
}

ShareEncoder pieceEncoder(const PieceRequest& request, const glm::vec3& background, int threads) {
  return inBands(background, threads, [request](const std::uint8_t* rgba, const PixelRect& band) {
    const std::size_t stride = static_cast<std::size_t>(band.width()) * 4;
    // One TurboJPEG handle per thread: a handle is not shared between threads.
    thread_local JpegEncoder jpeg;
    std::vector<EncodedPiece> pieces;
    for (std::size_t i = 0; i < request.regions.size(); ++i) {
      const PixelRect rect = intersect(request.regions[i], band);
      if (rect.empty()) continue;
      const std::uint8_t* first =
          rgba + static_cast<std::size_t>(rect.y0 - band.y0) * stride + static_cast<std::size_t>(rect.x0) * 4;
      for (const auto& codec : request.codecs) {
        EncodedPiece piece;
        if (codec == kCodecPng) {
          piece = encodePngRows(first, stride, rect);
        } else if (codec == kCodecJpeg) {
          piece.rect = rect;
          piece.codec = kCodecJpeg;
          piece.bytes = jpeg.encode(first, rect.width(), rect.height(), request.jpegQuality, request.chroma, stride);
        } else {
          fail("frame command", "unknown codec '" + codec + "'");
        }
        piece.region = static_cast<int>(i);
        pieces.push_back(std::move(piece));
      }
    }
    return pieces;
  });
}

std::vector<EncodedPiece> joinRegions(std::vector<EncodedPiece> pieces, const std::vector<PixelRect>& regions) {
  std::vector<EncodedPiece> joined;
  std::map<int, std::vector<EncodedPiece>> rows;
  for (auto& piece : pieces) {
    if (piece.codec != kCodecPngRows) {
      joined.push_back(std::move(piece));
      continue;
    }
    if (piece.region < 0 || piece.region >= static_cast<int>(regions.size()))
      fail("encoded pieces", "a piece names region " + std::to_string(piece.region));
    rows[piece.region].push_back(std::move(piece));
  }
  for (auto& [region, parts] : rows) {
    EncodedPiece png;
    png.rect = regions[static_cast<std::size_t>(region)];
    png.region = region;
    png.codec = kCodecPng;
    png.bytes = assemblePng(png.rect, std::move(parts));
    joined.push_back(std::move(png));
  }
  return joined;
}

}  // namespace vl3::serve
