// `vl3 serve`: flags into a Scene and the server's options, SIGINT/SIGTERM into a stop flag,
// then vl3::serve::serve over the single-process or the per-rank driver.
#include "serve_command.hpp"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <iostream>

#include "commands.hpp"
#include "vl3/error.hpp"
#include "vl3/model/compositor_choice.hpp"
#include "vl3/parse.hpp"
#include "vl3/pipeline/distributed.hpp"
#include "vl3/registry.hpp"
#ifdef VL3_WITH_SERVE
#include "vl3/serve/view_server.hpp"
#endif

namespace vl3::app {

void ServeCommand::add(CLI::App& app) {
  command_ = app.add_subcommand("serve", "serve a scene to browsers: turn it, edit its transfer function, stream it");
  command_->add_option("scene", sceneFile, "scene file (JSON); flags override it");
  sceneFlags.add(*command_, [](const SceneSetting& setting) {
    return setting.key != "out" && setting.key != "timings" && setting.key != "frames";
  });
  sceneFlags.addComponentSettings(*command_, builtinRegistries().settings);
  command_->add_option("--listen", listen, "HOST:PORT to listen on (default 127.0.0.1:8080; port 0: any free port)");
  command_->add_option("--token", token,
                       "the token every request must carry (default: a random 128-bit one; at least 16 of "
                       "A-Z a-z 0-9 - _ . ~)");
  command_->add_option(
      "--target-fps", targetFps,
      "the lowest frame rate to hold while the view moves (default 15; frames also fit the input's pace)");
  command_->add_option("--max-clients", maxClients, "WebSocket clients at once (default 8)");
  command_->add_option("--max-size", maxSize, "the largest view a client may ask for, WxH (default 4096x4096)");
  command_->add_option("--still", still, "codec of the still after input stops: jpeg, png or both (default)");
  command_->add_option("--wall", wall,
                       "drive a display wall: COLSxROWS tiles of --tile WxH, or a layout file (JSON); each "
                       "display opens /wall?token=T&tile=C,R");
  command_->add_option("--tile", tile, "with --wall COLSxROWS: each tile's size in pixels, WxH");
  command_->add_option("--bezel", bezel,
                       "with --wall COLSxROWS: the pixels hidden between neighbouring tiles, BX,BY (default 0,0)");
  command_->add_option("--wall-timeout", wallTimeout,
                       "seconds a wall waits for a tile's acknowledgement before it swaps without it (default 2)");
}

#ifdef VL3_WITH_SERVE
namespace {

std::atomic<bool> stopRequested{false};

extern "C" void requestStop(int) { stopRequested = true; }

// SIGINT and SIGTERM end the server cleanly: under mpiexec every rank gets them, and rank 0
// tells the others to stop, so none is left waiting.
void installStopHandlers() {
  struct sigaction action {};
  action.sa_handler = requestStop;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  std::signal(SIGPIPE, SIG_IGN);  // a client that goes away mid-write is an error code, not a signal
}

serve::ServerOptions serverOptions(const std::string& listen, const std::string& token, int maxClients) {
  serve::ServerOptions options;
  const auto colon = listen.rfind(':');
  if (colon == std::string::npos || colon == 0) fail("--listen", "'" + listen + "' is not HOST:PORT");
  options.host = listen.substr(0, colon);
  if (options.host.size() > 2 && options.host.front() == '[' && options.host.back() == ']')
    options.host = options.host.substr(1, options.host.size() - 2);
  const std::int64_t port = parseInteger(listen.substr(colon + 1), "--listen port");
  if (port < 0 || port > 65535) fail("--listen", "port " + std::to_string(port) + " is not from 0 to 65535");
  options.port = static_cast<unsigned short>(port);
  options.token = token.empty() ? serve::randomToken() : token;
  if (options.token.size() < 16 ||
      options.token.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_.~") !=
          std::string::npos)
    fail("--token", "must be at least 16 characters of A-Z a-z 0-9 - _ . ~");
  if (maxClients < 1 || maxClients > 1000) fail("--max-clients", "must be from 1 to 1000");
  options.maxClients = maxClients;
  return options;
}

// "AxB" as two counts of at least 1 (a wall's columns and rows, a tile's pixels).
std::pair<int, int> parsePair(const std::string& text, const std::string& flag, const std::string& what) {
  const auto x = text.find('x');
  if (x == std::string::npos) fail(flag, "'" + text + "' is not " + what);
  const auto a = parseInteger(text.substr(0, x), flag), b = parseInteger(text.substr(x + 1), flag);
  if (a < 1 || b < 1 || a > kMaxImageSide || b > kMaxImageSide)
    fail(flag, "'" + text + "': each of " + what + " must be from 1 to " + std::to_string(kMaxImageSide));
  return {static_cast<int>(a), static_cast<int>(b)};
}

// --wall COLSxROWS with --tile and --bezel, or --wall FILE.
serve::WallLayout wallOptions(const std::string& wall, const std::string& tile, const std::string& bezel) {
  const bool grid = wall.find_first_not_of("0123456789x") == std::string::npos;
  if (!grid) {
    if (!tile.empty() || !bezel.empty())
      fail(tile.empty() ? "--bezel" : "--tile", "comes with --wall COLSxROWS, not a layout file");
    return serve::readWallLayout(wall);
  }
  const auto [columns, rows] = parsePair(wall, "--wall", "COLSxROWS");
  if (tile.empty()) fail("--tile", "--wall COLSxROWS needs each tile's size, --tile WxH");
  const auto [width, height] = parsePair(tile, "--tile", "WxH");
  int bx = 0, by = 0;
  if (!bezel.empty()) {
    const auto values = parseIntList(bezel, "--bezel");
    if (values.size() != 2) fail("--bezel", "expected BX,BY (two numbers of pixels)");
    bx = values[0];
    by = values[1];
  }
  auto layout = serve::gridWall(columns, rows, width, height, bx, by);
  serve::checkWall(layout, "--wall");
  return layout;
}

}  // namespace
#endif

int ServeCommand::run(Communicator* ranks, const std::function<void(int)>& abortAll) {
#ifndef VL3_WITH_SERVE
  (void)ranks, (void)abortAll;
  fail("vl3 serve", "this vl3 was built without the server (VL3_SERVE: needs libboost-dev and libturbojpeg0-dev)");
#else
  Scene scene;
  serve::ServeOptions options;
  const auto assemble = [&] {
    if (!sceneFile.empty()) scene = readSceneFile(sceneFile, builtinRegistries().settings);
    sceneFlags.apply(scene);
    validateScene(scene);
    scene.frames = 1;
    options.server = serverOptions(listen, token, maxClients);
    if (!(targetFps > 0 && targetFps <= 240)) fail("--target-fps", "must be above 0 and at most 240");
    options.targetFps = targetFps;
    parseImageSize(maxSize, options.limits.maxWidth, options.limits.maxHeight, "--max-size");
    options.still = serve::parseStillCodec(still, "--still");
    options.calibration = scene.calibration;
    if (!wall.empty()) {
      options.wall = wallOptions(wall, tile, bezel);
      scene.width = options.wall->width;
      scene.height = options.wall->height;
    } else if (!tile.empty() || !bezel.empty()) {
      fail(tile.empty() ? "--bezel" : "--tile", "only with --wall");
    }
    // The scene's own size (a wall's frame) is allowed, whatever --max-size lets a client ask for.
    options.limits.maxWidth = std::max(options.limits.maxWidth, scene.width);
    options.limits.maxHeight = std::max(options.limits.maxHeight, scene.height);
    if (!(wallTimeout > 0 && wallTimeout <= 60)) fail("--wall-timeout", "must be above 0 and at most 60 seconds");
    options.wallTimeout = std::chrono::milliseconds(static_cast<long>(wallTimeout * 1000));
  };
  if (ranks)
    agreeOnPhase(*ranks, assemble);
  else
    assemble();
  const bool rankZero = !ranks || ranks->rank() == 0;
  if (rankZero && !serve::isLoopback(options.server.host))
    std::cerr << "vl3: warning: listening on " << options.server.host
              << ", not loopback: anyone who can reach it and has the token sees the data\n";
  installStopHandlers();
  const auto announce = [](const std::string& url) { std::cout << "vl3: serving at " << url << std::endl; };
  if (!ranks) {
    const auto driver = makeLocalDriver(builtinRegistries(), scene);
    return serve::serve(*driver, scene, nullptr, options, stopRequested, announce);
  }
  return runAsRank(
      *ranks,
      [&] {
        const auto driver =
            makeRankDriver(builtinRegistries(), scene, *ranks, model::compositorChooser(builtinRegistries(), scene));
        return serve::serve(*driver, scene, ranks, options, stopRequested, announce);
      },
      abortAll);
#endif
}

}  // namespace vl3::app
