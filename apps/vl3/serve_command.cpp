// `vl3 serve`: flags into a Scene and the server's options, SIGINT/SIGTERM into a stop flag,
// then vl3::serve::serve over the single-process or the per-rank driver.
#include "serve_command.hpp"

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
