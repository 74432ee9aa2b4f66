// The one frame loop: a driver renders and composites a frame for any camera and settings
// (in one process, or as one rank of many); runFrames takes a driver through a scene's frames.
#pragma once
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "vl3/communicator.hpp"
#include "vl3/compositor.hpp"
#include "vl3/image.hpp"
#include "vl3/image_pieces.hpp"
#include "vl3/pipeline/scene.hpp"
#include "vl3/timing.hpp"

namespace vl3 {

// Encodes the rows of the final frame one rank holds (docs/streaming.md). Every rank calls it
// on its own share, so it must depend on nothing but the share and what every rank knows.
using ShareEncoder = std::function<std::vector<EncodedPiece>(const ImageShare& share)>;

// What one frame is rendered with besides the loaded data: what a batch orbit sets per frame
// and what an interactive client may change between frames.
struct FrameRequest {
  Camera camera;
  int width = 0;
  int height = 0;
  RenderParams params;
  // Set: each rank encodes its share of the final frame and rank 0 receives only the pieces
  // (scene key encode_on "ranks"); unset: rank 0 receives the composited image.
  ShareEncoder encodeShare;
};

// One frame: the composited image or, when the request encoded shares, every rank's pieces
// (both on rank 0 only), every stage this rank timed for it, and its record (rank 0's holds
// every rank's, reduced).
struct Frame {
  Image image;
  std::vector<EncodedPiece> pieces;
  StageTimer timer;
  nlohmann::json record;
};

// This rank's share encoded (stage encode; counters encoded_pixels and stream_bytes).
std::vector<EncodedPiece> encodeShare(const ImageShare& share, const ShareEncoder& encode, StageTimer& timer);
// Every rank's pieces to rank 0 (stage stream): all of them there, none elsewhere. Every rank
// calls it, with pieces or without.
std::vector<EncodedPiece> gatherPieces(Communicator& comm, std::vector<EncodedPiece> mine, StageTimer& timer);

// Encodes a band of whole rows of the frame (`rows`) from their 8-bit RGBA, rows packed.
using BandEncoder = std::function<std::vector<EncodedPiece>(const std::uint8_t* rgba, const PixelRect& rows)>;
// A share cut into bands of rows, one per thread (`threads`; 0: every core), each band turned
// to 8 bits over the background and encoded by `encode` on its thread.
ShareEncoder inBands(const glm::vec3& background, int threads, BandEncoder encode);
// The batch writer's encoder: PNG rows in bands, joined by assemblePng.
ShareEncoder pngRowsEncoder(const glm::vec3& background, int threads);

class FrameDriver {
 public:
  virtual ~FrameDriver() = default;

  // The loaded data as every rank sees it: the global lattice, the voxel type, the value
  // range over all ranks, and the backend (and its device) that renders it.
  virtual const Geometry& global() const = 0;
  virtual VoxelType voxelType() const = 0;
  virtual const ValueRange& range() const = 0;
  virtual std::string backendName() const = 0;
  virtual std::string deviceName() const = 0;
  virtual int ranks() const = 0;
  virtual bool isRankZero() const = 0;
  // The data's histogram over range() (every rank calls it; ghost layers count twice, which a
  // transfer-function editor's picture does not show).
  virtual Histogram histogram(int bins) = 0;

  // Renders and composites one frame: stages and counters into frame.timer, the image into
  // frame.image. Failures are agreed on, so every rank throws the same error.
  virtual void render(const FrameRequest& request, Frame& frame) = 0;
  // Runs `phase` so that a failure on any rank (a file rank 0 could not write) reaches all.
  virtual void agree(const std::function<void()>& phase) = 0;
  // Completes this rank's frame record with the driver's own fields and reduces it across
  // ranks: the record rank 0 writes (other ranks get an empty one).
  virtual nlohmann::json finishRecord(nlohmann::json mine) = 0;

  // The stages of loading and setting up (load, partition, upload): the first frame's.
  const StageTimer& setupStages() const { return setup_; }

 protected:
  StageTimer setup_;
};

// Every check of a scene that needs no data, for every driver: image size, step, frames,
// blocks, early termination, threads. Throws vl3::Error naming the flag.
void validateScene(const Scene& scene);

// A frame of a whole run, as runFrames returns it.
struct FrameReport {
  int frame = 0;
  StageTimer timer;
  nlohmann::json record;  // one JSON line of the timings file
};

// One frame's JSON record: what was rendered, per-stage seconds and counters. Its "camera"
// and "volume" with "geometry" (origin, spacing) let the model see the frame as it was seen.
nlohmann::json frameRecord(const Scene& scene, const Geometry& geometry, const Camera& camera, VoxelType type,
                           const std::string& backend, int frame, int ranks, const StageTimer& timer);
// The camera and volume lattice a record was rendered with, if it has them (records from
// before they were written do not); throws vl3::Error naming the malformed field.
std::optional<Camera> recordCamera(const nlohmann::json& record);
std::optional<Geometry> recordGeometry(const nlohmann::json& record);

// The scene's frames (an orbit when frames > 1) through `driver`: each frame's camera, the
// PNG (rank 0), the record and a progress line (`progress`, more than one frame), then the
// timings file. Returns the frame reports (records on rank 0 only).
std::vector<FrameReport> runFrames(FrameDriver& driver, const Scene& scene,
                                   const std::function<void(const std::string&)>& progress);

// The output name of frame i: the path itself for one frame, else name_0000.png.
std::string frameOutputPath(const std::string& out, int frame, int frames);

}  // namespace vl3
