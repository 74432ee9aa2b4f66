// `vl3 serve`'s render loop: one shared view that every client sees and any may drive, rendered
// through the frame loop's driver on demand; under MPI rank 0 broadcasts one frame command per
// frame and every rank renders and composites it.
#pragma once
#include <atomic>
#include <chrono>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>

#include "vl3/communicator.hpp"
#include "vl3/pipeline/frame_loop.hpp"
#include "vl3/serve/client_message.hpp"
#include "vl3/serve/http_server.hpp"
#include "vl3/serve/wall.hpp"

namespace vl3::serve {

enum class StillCodec { Jpeg, Png, Both };
StillCodec parseStillCodec(const std::string& text, const std::string& where);

struct ServeOptions {
  ServerOptions server;
  double targetFps = 15.0;
  StillCodec still = StillCodec::Both;
  LiveLimits limits;
  std::string calibration;         // a `vl3 model calibrate` file whose render terms seed the quality choice
  std::optional<WallLayout> wall;  // --wall: the view is the wall's frame, each tile a page
  std::chrono::milliseconds wallTimeout{2000};
};

// The scene's settings a client sees and may change (sceneToJson of those keys), with the
// camera made explicit (eye, target, up) so a viewer can turn it, and the input as an absolute
// path so a saved scene renders from anywhere.
nlohmann::json liveSceneJson(const Scene& scene, const Geometry& geometry);

// The scene with the query's parameters (any live scene key, camera keys by their own name:
// azimuth=30, size=640x480) given as a flag would give them; throws vl3::Error naming the one
// that is wrong.
Scene sceneWithQuery(const Scene& scene, const std::map<std::string, std::string>& query, const LiveLimits& limits);

// Serves `scene` until `stop` turns true. Rank 0 (or the one process: comm null) listens,
// prints the viewer's URL on `announce`, and renders; other ranks follow rank 0's commands.
// Returns the exit status: 0 when stopped, 1 after a failure every rank agreed on.
int serve(FrameDriver& driver, const Scene& scene, Communicator* comm, const ServeOptions& options,
          const std::atomic<bool>& stop, const std::function<void(const std::string&)>& announce);

}  // namespace vl3::serve
