// The frame loop every way of running vl3 shares: a camera per frame, the driver's frame,
// the PNG, the record, the progress line and the timings file.
#include "vl3/pipeline/frame_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iomanip>
#include <iterator>
#include <sstream>
#include <system_error>
#include <thread>

#include "json_fields.hpp"
#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/wire.hpp"

namespace vl3 {

void validateScene(const Scene& scene) {
  checkImageSize(scene.width, scene.height, "--size");
  if (!(scene.step > 0.0) || !std::isfinite(scene.step)) fail("--step", "sample spacing must be a positive number");
  if (scene.frames < 1) fail("--frames", "frame count must be at least 1");
  if (scene.blocks < 1) fail("--blocks", "block count must be at least 1");
  if (!(scene.earlyTermination > 0.0)) fail("--early-termination", "threshold must be positive");
  if (scene.threads < 0) fail("--threads", "thread count must be 0 (all cores) or more");
  if (scene.encodeOn != "ranks" && scene.encodeOn != "root")
    fail("--encode-on", "'" + scene.encodeOn + "' is not where frames are encoded (expected ranks or root)");
  if (scene.wire != "auto" && !wireFormatNamed(scene.wire))
    fail("--wire", "'" + scene.wire + "' is not a wire format (expected auto, float32, half or rgba8)");
  if (scene.sharedMemory != "auto" && scene.sharedMemory != "off")
    fail("--shared-memory", "'" + scene.sharedMemory + "' is not a choice (expected auto or off)");
}

std::vector<EncodedPiece> encodeShare(const ImageShare& share, const ShareEncoder& encode, StageTimer& timer) {
  std::vector<EncodedPiece> pieces;
  {
    auto scope = timer.measure(stage::encode);
    if (share.rowCount > 0) pieces = encode(share);
  }
  double bytes = 0;
  for (const auto& piece : pieces) bytes += static_cast<double>(piece.bytes.size());
  timer.count("encoded_pixels", static_cast<double>(share.rowCount) * share.width);
  timer.count("stream_bytes", bytes);
  return pieces;
}

std::vector<EncodedPiece> gatherPieces(Communicator& comm, std::vector<EncodedPiece> mine, StageTimer& timer) {
  if (comm.size() == 1) return mine;
  auto scope = timer.measure(stage::stream);
  const auto parts = comm.gather(0, packPieces(mine));
  if (comm.rank() != 0) return {};
  for (std::size_t r = 1; r < parts.size(); ++r) {
    auto theirs = unpackPieces(parts[r]);
    std::move(theirs.begin(), theirs.end(), std::back_inserter(mine));
  }
  return mine;
}

ShareEncoder inBands(const glm::vec3& background, int threads, BandEncoder encode) {
  return [background, threads, encode = std::move(encode)](const ImageShare& share) {
    // Bands of rows on threads of their own, each converted and encoded apart: PNG rows join
    // whatever the cut, and JPEG pieces are drawn where they belong.
    const int bands = std::clamp(threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency()), 1,
                                 std::max(1, share.rowCount / 16));
    std::vector<std::vector<EncodedPiece>> pieces(static_cast<std::size_t>(bands));
    std::vector<std::exception_ptr> failures(pieces.size());
    const auto encodeBand = [&](int band) {
      try {
        const int first = share.rowCount * band / bands, last = share.rowCount * (band + 1) / bands;
        const std::size_t offset = static_cast<std::size_t>(first) * share.width;
        const std::size_t count = static_cast<std::size_t>(last - first) * share.width;
        std::vector<std::uint8_t> rgba(count * 4);
        toRgba8(share.pixels.data() + offset, count, background, rgba.data());
        pieces[static_cast<std::size_t>(band)] =
            encode(rgba.data(), {0, share.firstRow + first, share.width, share.firstRow + last});
      } catch (...) {
        failures[static_cast<std::size_t>(band)] = std::current_exception();
      }
    };
    std::vector<std::thread> workers;
    for (int band = 1; band < bands; ++band) {
      try {
        workers.emplace_back(encodeBand, band);
      } catch (const std::system_error&) {
        encodeBand(band);  // no thread to be had: this one encodes the band itself
      }
    }
    encodeBand(0);
    for (auto& worker : workers) worker.join();
    for (const auto& failure : failures)
      if (failure) std::rethrow_exception(failure);
    std::vector<EncodedPiece> all;
    for (auto& band : pieces) std::move(band.begin(), band.end(), std::back_inserter(all));
    return all;
  };
}

ShareEncoder pngRowsEncoder(const glm::vec3& background, int threads) {
  return inBands(background, threads, [](const std::uint8_t* rgba, const PixelRect& rows) {
    return std::vector<EncodedPiece>{encodePngRows(rgba, static_cast<std::size_t>(rows.width()) * 4, rows)};
  });
}

namespace {

nlohmann::json vectorJson(const glm::dvec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }

// A field of a record's object, read as the scene parser reads its own (failing with the key).
const nlohmann::json& field(const nlohmann::json& object, const std::string& path, const std::string& key) {
  if (!object.is_object() || !object.contains(key)) fail("timing record", "'" + path + "." + key + "' is missing");
  return object[key];
}

}  // namespace

std::optional<Camera> recordCamera(const nlohmann::json& record) {
  using namespace json_fields;
  if (!record.contains("camera")) return std::nullopt;
  const auto& c = record["camera"];
  const std::string source = "timing record";
  Camera camera;
  camera.projection = named(field(c, "camera", "projection"), kProjectionNames, source, "camera.projection");
  camera.eye = vec3(field(c, "camera", "eye"), source, "camera.eye");
  camera.target = vec3(field(c, "camera", "target"), source, "camera.target");
  camera.up = vec3(field(c, "camera", "up"), source, "camera.up");
  camera.fovYDegrees = number(field(c, "camera", "fov_y"), source, "camera.fov_y");
  camera.orthoHeight = number(field(c, "camera", "ortho_height"), source, "camera.ortho_height");
  camera.nearDistance = number(field(c, "camera", "near"), source, "camera.near");
  return camera;
}

std::optional<Geometry> recordGeometry(const nlohmann::json& record) {
  using namespace json_fields;
  if (!record.contains("geometry") || !record.contains("volume")) return std::nullopt;
  const std::string source = "timing record";
  const glm::dvec3 dims = vec3(record["volume"], source, "volume");
  Geometry geometry;
  geometry.dims =
      Index3(static_cast<std::int64_t>(dims.x), static_cast<std::int64_t>(dims.y), static_cast<std::int64_t>(dims.z));
  geometry.origin = vec3(field(record["geometry"], "geometry", "origin"), source, "geometry.origin");
  geometry.spacing = vec3(field(record["geometry"], "geometry", "spacing"), source, "geometry.spacing");
  return geometry;
}

nlohmann::json frameRecord(const Scene& scene, const Geometry& geometry, const Camera& camera, VoxelType type,
                           const std::string& backend, int frame, int ranks, const StageTimer& timer) {
  nlohmann::json record;
  record["frame"] = frame;
  record["backend"] = backend;
  record["ranks"] = ranks;
  record["blocks"] = ranks > 1 ? ranks : scene.blocks;
  record["image"] = {scene.width, scene.height};
  record["volume"] = {geometry.dims.x, geometry.dims.y, geometry.dims.z};
  record["geometry"] = {{"origin", vectorJson(geometry.origin)}, {"spacing", vectorJson(geometry.spacing)}};
  record["camera"] = {{"projection", nameOf(kProjectionNames, camera.projection)},
                      {"eye", vectorJson(camera.eye)},
                      {"target", vectorJson(camera.target)},
                      {"up", vectorJson(camera.up)},
                      {"fov_y", camera.fovYDegrees},
                      {"ortho_height", camera.orthoHeight},
                      {"near", camera.nearDistance}};
  record["voxel_type"] = voxelTypeName(type);
  record["voxel_bytes"] = voxelSize(type);
  record["step"] = scene.step;
  record["interpolation"] = interpolationName(scene.interpolation);
  record["effects"] = scene.effects.variantName();
  record["stages"] = timer.stagesJson();
  record["counters"] = timer.counters();
  record["total_seconds"] = timer.total();
  return record;
}

std::string frameOutputPath(const std::string& out, int frame, int frames) {
  if (frames <= 1) return out;
  const auto dot = out.rfind('.');
  const auto slash = out.rfind('/');
  const bool hasExt = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  char number[16];
  std::snprintf(number, sizeof number, "_%04d", frame);
  return hasExt ? out.substr(0, dot) + number + out.substr(dot) : out + number;
}

namespace {

std::string progressLine(const FrameDriver& driver, int frame, int frames, const nlohmann::json& record) {
  std::ostringstream line;
  line << "vl3: frame " << frame + 1 << "/" << frames;
  if (driver.ranks() > 1) line << " on " << driver.ranks() << " ranks";
  line << " in " << std::fixed << std::setprecision(3) << record["total_seconds"].get<double>() << " s";
  return line.str();
}

}  // namespace

std::vector<FrameReport> runFrames(FrameDriver& driver, const Scene& scene,
                                   const std::function<void(const std::string&)>& progress) {
  const TransferFunction tf = sceneTransferFunction(scene, driver.range());
  FrameRequest request{Camera{}, scene.width, scene.height, renderParams(scene, tf), {}};
  // Only a frame that is written is encoded: each rank its own rows, or (encode_on root) rank 0
  // the gathered frame, with the same encoder.
  const ShareEncoder encoder = pngRowsEncoder(glm::vec3(scene.background), scene.threads);
  const bool onRanks = scene.encodeOn == "ranks";
  if (!scene.out.empty() && onRanks) request.encodeShare = encoder;
  const double aspect = static_cast<double>(scene.width) / scene.height;
  std::vector<FrameReport> reports;
  std::string lines;
  for (int index = 0; index < scene.frames; ++index) {
    Frame frame;
    if (index == 0) frame.timer.merge(driver.setupStages());
    request.camera = frameCamera(scene.camera, driver.global(), aspect, index, scene.frames);
    driver.render(request, frame);
    driver.agree([&] {
      if (!driver.isRankZero() || scene.out.empty()) return;
      if (!onRanks) {
        const ImageShare whole{scene.width, scene.height, 0, scene.height, std::move(frame.image.pixels())};
        frame.pieces = encodeShare(whole, encoder, frame.timer);
      }
      auto scope = frame.timer.measure(stage::write);
      writePngFile(assemblePng({0, 0, scene.width, scene.height}, std::move(frame.pieces)),
                   frameOutputPath(scene.out, index, scene.frames));
    });
    nlohmann::json mine = frameRecord(scene, driver.global(), request.camera, driver.voxelType(), driver.backendName(),
                                      index, driver.ranks(), frame.timer);
    if (!driver.deviceName().empty()) mine["device"] = driver.deviceName();
    FrameReport report{index, std::move(frame.timer), driver.finishRecord(std::move(mine))};
    if (driver.isRankZero()) {
      lines += report.record.dump() + "\n";
      if (progress && scene.frames > 1) progress(progressLine(driver, index, scene.frames, report.record));
    }
    reports.push_back(std::move(report));
  }
  driver.agree([&] {
    if (driver.isRankZero() && !scene.timings.empty()) writeTextAtomically(scene.timings, lines);
  });
  return reports;
}

}  // namespace vl3
