// The render loop of `vl3 serve`: client messages change one shared scene under a lock; the
// loop renders what the interaction state asks for, at the quality the chooser predicts meets
// the frame budget, encodes it once and offers it to every client (latest frame wins).
#include "vl3/serve/view_server.hpp"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <mutex>
#include <set>

#include "vl3/error.hpp"
#include "vl3/model/model_calibration.hpp"
#include "vl3/pipeline/distributed.hpp"
#include "vl3/pipeline/scene_settings.hpp"
#include "vl3/serve/frame_pieces.hpp"
#include "vl3/serve/interaction.hpp"
#include "vl3/serve/jpeg.hpp"
#include "vl3/serve/viewer_assets.hpp"
#include "vl3/serve/wire.hpp"

namespace vl3::serve {

using nlohmann::json;

StillCodec parseStillCodec(const std::string& text, const std::string& where) {
  if (text == "jpeg") return StillCodec::Jpeg;
  if (text == "png") return StillCodec::Png;
  if (text == "both") return StillCodec::Both;
  fail(where, "'" + text + "' is not a still codec (expected jpeg, png or both)");
}

namespace {

constexpr int kCommandTag = 9100;
constexpr std::size_t kMaxWaitingSnapshots = 8;
constexpr int kInteractiveJpegQuality = 50;
constexpr int kStillJpegQuality = 90;
constexpr int kHistogramBins = 256;

json onlyKeys(const json& full, const std::set<std::string>& keys) {
  json out = json::object();
  for (const auto& key : keys) {
    const auto dot = key.find('.');
    if (dot == std::string::npos) {
      if (full.contains(key)) out[key] = full[key];
    } else {
      const std::string group = key.substr(0, dot), name = key.substr(dot + 1);
      if (full.contains(group) && full[group].contains(name)) out[group][name] = full[group][name];
    }
  }
  return out;
}

// A frame command: the view's settings, the size and step to render it at and what each rank
// encodes of it, or stop.
struct FrameCommand {
  json scene;  // liveSceneKeys() of the view
  int width = 0, height = 0;
  double stepFactor = 1.0;
  PieceRequest pieces;  // no codecs: rank 0 gets the image
  bool stop = false;
  int status = 0;

  json toJson() const {
    return {{"scene", scene},
            {"width", width},
            {"height", height},
            {"step_factor", stepFactor},
            {"pieces", pieces.toJson()},
            {"stop", stop},
            {"status", status}};
  }
  static FrameCommand fromJson(const json& j) {
    return {j.at("scene"),
            j.at("width").get<int>(),
            j.at("height").get<int>(),
            j.at("step_factor").get<double>(),
            PieceRequest::fromJson(j.at("pieces")),
            j.at("stop").get<bool>(),
            j.at("status").get<int>()};
  }
};

// Renders a command on this rank: every rank builds the same request from the same command.
// With codecs, each rank encodes its share (encode_on ranks) or rank 0 the whole frame (root),
// with the same encoder; rank 0's frame then holds the pieces.
void renderCommand(FrameDriver& driver, const Scene& base, const FrameCommand& command, Frame& frame) {
  Scene scene = base;
  applySceneChange(scene, command.scene, "frame command", liveSceneKeys());
  scene.step *= command.stepFactor;
  const TransferFunction tf = sceneTransferFunction(scene, driver.range());
  const double aspect = static_cast<double>(scene.width) / scene.height;
  FrameRequest request{frameCamera(scene.camera, driver.global(), aspect, 0, 1),
                       command.width,
                       command.height,
                       renderParams(scene, tf),
                       {}};
  const bool encode = !command.pieces.codecs.empty();
  const ShareEncoder encoder =
      encode ? pieceEncoder(command.pieces, glm::vec3(scene.background), scene.threads) : ShareEncoder{};
  if (encode && scene.encodeOn == "ranks") request.encodeShare = encoder;
  driver.render(request, frame);
  if (encode && !request.encodeShare && driver.isRankZero()) {
    const ImageShare whole{command.width, command.height, 0, command.height, std::move(frame.image.pixels())};
    frame.image = Image();
    frame.pieces = encodeShare(whole, encoder, frame.timer);
  }
}

// Ranks other than 0: render every command until a stop arrives. A failure every rank agreed
// on is rank 0's to report; the next command goes on.
int followCommands(FrameDriver& driver, const Scene& base, Communicator& comm) {
  for (;;) {
    const Message message = comm.receive(0, kCommandTag);
    const auto command = FrameCommand::fromJson(json::parse(toText(message)));
    if (command.stop) return command.status;
    Frame frame;
    try {
      renderCommand(driver, base, command, frame);
    } catch (const AgreedError&) {
    }
  }
}

const char* contentTypeOf(const std::string& path) {
  if (path.ends_with(".js")) return "text/javascript; charset=utf-8";
  if (path.ends_with(".css")) return "text/css; charset=utf-8";
  return "text/html; charset=utf-8";
}

class ViewLoop {
 public:
  ViewLoop(FrameDriver& driver, const Scene& scene, Communicator* comm, const ServeOptions& options,
           const std::atomic<bool>& stop)
      : driver_(driver),
        base_(scene),
        comm_(comm),
        options_(options),
        stop_(stop),
        budget_(interactiveBudget(options.targetFps, std::nullopt)),
        view_(scene),
        lastGood_(scene),
        barrier_(options.wallTimeout) {
    if (!options.calibration.empty()) seedChooser(model::readCalibration(options.calibration).parameters);
  }

  // The network thread ends first: its handlers reach into this loop.
  ~ViewLoop() {
    if (server_) server_->stop();
  }
  ViewLoop(const ViewLoop&) = delete;
  ViewLoop& operator=(const ViewLoop&) = delete;

  int run(const std::function<void(const std::string&)>& announce) {
    histogram_ = driver_.histogram(kHistogramBins);
    // The first frame proves the scene renders before anyone is told to connect.
    Frame first;
    try {
      render(commandFor(view_, 1.0, 1.0), first);
    } catch (const Error&) {
      stopFollowers(1);
      throw;
    }
    recordCost(first, commandFor(view_, 1.0, 1.0), first.timer.total());
    server_ = std::make_unique<HttpServer>(options_.server, handlers());
    server_->start();
    announce("http://" + options_.server.host + ":" + std::to_string(server_->port()) +
             "/?token=" + options_.server.token);
    int status = 1;
    try {
      status = loop();
    } catch (...) {
      stopFollowers(1);
      throw;
    }
    server_->stop(std::chrono::milliseconds(500));  // the clients get why, and a close frame
    stopFollowers(status);
    return status;
  }

 private:
  struct Snapshot {
    Scene scene;
    std::function<void(HttpReply)> respond;
  };

  ServerHandlers handlers() {
    ServerHandlers h;
    h.get = [this](const HttpRequest& request, std::function<void(HttpReply)> respond) {
      get(request, std::move(respond));
    };
    h.admit = [this](const HttpRequest& request) { return tileProblem(request); };
    h.opened = [this](const std::shared_ptr<ClientLink>& link) { opened(link); };
    h.text = [this](ClientLink& link, const std::string& text) { received(link, text); };
    h.closed = [this](ClientLink& link) {
      std::lock_guard lock(mutex_);
      clients_.erase(link.id());
      inputs_.erase(link.id());
      if (tiles_.erase(link.id())) apply(barrier_.leave(link.id(), Clock::now()));
    };
    return h;
  }

  // --- the wall ---

  // Why the tile a /wall or /ws address names cannot be served ("" when it can, or names none).
  std::string tileProblem(const HttpRequest& request) const {
    const auto tile = request.query.find("tile");
    if (tile == request.query.end()) return "";
    if (!options_.wall) return "tile=" + tile->second + ": this server drives no wall (vl3 serve --wall)";
    try {
      options_.wall->tileIndex(tile->second, "tile");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }

  // Carries out what the barrier says (under mutex_): every tile shows frame `swap`, then gets `send`.
  void apply(const WallBarrier::Step& step) {
    if (step.swap) {
      const std::string swap = json{{"type", "swap"}, {"seq", *step.swap}}.dump();
      for (const auto& [id, link] : tiles_) link->sendText(swap);
    }
    if (step.send)
      for (const auto& [id, link] : tiles_) link->offerFrame(step.send);
  }

  void seedChooser(const model::Parameters& m) {
    const double lanes = std::max(1.0, m.Frag_GPU);
    const double perSample = (m.T_ProcessSampleMarginal > 0 ? m.T_ProcessSampleMarginal : m.T_ProcessSample) / lanes;
    // Interactive frames are JPEG at quality 50, each rank encoding its share (T_Encode).
    double encodePerPixel = 0;
    for (const auto& codec : m.codecs)
      if (codec.codec == "jpeg-q50") encodePerPixel = codec.T_EncodePixel / driver_.ranks();
    chooser_.seed(m.T_RenderFixed, m.T_PixelMarginal / lanes + encodePerPixel, perSample);
  }

  // --- the network thread ---

  void get(const HttpRequest& request, std::function<void(HttpReply)> respond) {
    if (request.path == "/snapshot.png") {
      std::lock_guard lock(mutex_);
      Scene scene;
      try {
        scene = sceneWithQuery(view_, request.query, options_.limits);
      } catch (const Error& e) {
        return respond({400, "text/plain; charset=utf-8", std::string(e.what()) + "\n"});
      }
      if (snapshots_.size() >= kMaxWaitingSnapshots)
        return respond({503, "text/plain; charset=utf-8", "too many snapshots waiting\n"});
      snapshots_.push_back({std::move(scene), std::move(respond)});
      wake_.notify_one();
      return;
    }
    if (request.path == "/wall" || request.path == "/wall.html") {
      if (!options_.wall)
        return respond({404, "text/plain; charset=utf-8", "this server drives no wall (vl3 serve --wall)\n"});
      if (!request.query.count("tile"))
        return respond({400, "text/plain; charset=utf-8", "a wall page needs its tile: /wall?token=T&tile=C,R\n"});
      if (const std::string why = tileProblem(request); !why.empty())
        return respond({400, "text/plain; charset=utf-8", why + "\n"});
    }
    const std::string path = request.path == "/"       ? "/index.html"
                             : request.path == "/wall" ? "/wall.html"
                                                       : request.path;
    const char* asset = viewerAsset(path);
    if (!asset) return respond({404, "text/plain; charset=utf-8", "no such route: " + request.path + "\n"});
    std::string body = asset;
    // The page's own requests carry the token as the page's address does.
    for (std::size_t at = body.find("{{TOKEN}}"); at != std::string::npos; at = body.find("{{TOKEN}}", at))
      body.replace(at, 9, options_.server.token);
    respond({200, contentTypeOf(path), std::move(body)});
  }

  void opened(const std::shared_ptr<ClientLink>& link) {
    std::lock_guard lock(mutex_);
    const auto tile = link->query().find("tile");
    if (tile != link->query().end()) {
      // Admitted, so the address is one of the wall's.
      link->showOnly(options_.wall->tileIndex(tile->second, "tile"));
      tiles_[link->id()] = link;
      barrier_.join(link->id());
    }
    clients_[link->id()] = link;
    link->sendText(sceneMessage(view_));
    interaction_.owe(Clock::now());
    wake_.notify_one();
  }

  void received(ClientLink& link, const std::string& text) {
    try {
      const ClientMessage message = parseClientMessage(text);
      if (message.type == ClientMessageType::Ack) {
        link.acknowledge(message.seq);
        std::lock_guard lock(mutex_);
        if (tiles_.count(link.id())) apply(barrier_.acknowledged(link.id(), message.seq, Clock::now()));
        return;
      }
      std::lock_guard lock(mutex_);
      if (message.type == ClientMessageType::Resize && options_.wall) return;  // the wall's size is fixed
      view_ = applyClientMessage(view_, message, options_.limits);
      if (message.type != ClientMessageType::Resize) inputs_[link.id()] = {message.seq, Clock::now()};
      if (message.type != ClientMessageType::Camera) sceneChanged_ = true;
      interaction_.input(Clock::now());
      wake_.notify_one();
    } catch (const Error& e) {
      link.sendText(errorMessage(e.what()));
      if (link.countError() >= kMaxClientErrors) {
        link.sendText(errorMessage("too many errors (" + std::to_string(kMaxClientErrors) + "): closing"));
        link.close();
      }
    }
  }

  // --- the render thread ---

  int loop() {
    std::unique_lock lock(mutex_);
    auto lastStats = Clock::now();
    while (!stop_) {
      const auto now = Clock::now();
      apply(barrier_.expire(now));
      if (now - lastStats >= std::chrono::seconds(1)) {
        sendStats();
        lastStats = now;
      }
      if (!snapshots_.empty()) {
        Snapshot snapshot = std::move(snapshots_.front());
        snapshots_.pop_front();
        lock.unlock();
        renderSnapshot(snapshot);
        lock.lock();
        continue;
      }
      if (sceneChanged_) {
        sceneChanged_ = false;
        const std::string message = sceneMessage(view_);
        for (const auto& [id, client] : clients_) client->sendText(message);
      }
      const auto quality = clients_.empty() ? std::nullopt : interaction_.next(now);
      if (quality) {
        const Scene scene = view_;
        budget_ = interactiveBudget(options_.targetFps, interaction_.inputInterval());
        std::map<int, ReflectedInput> inputs;
        for (const auto& [id, input] : inputs_)
          inputs[id] = {input.seq, std::chrono::duration<double>(now - input.arrived).count()};
        const auto clients = clients_;
        lock.unlock();
        const bool ok = renderForClients(scene, *quality, inputs, clients);
        lock.lock();
        if (!ok) return 1;
        continue;
      }
      Clock::duration wait = interaction_.untilStill(now).value_or(std::chrono::milliseconds(100));
      if (const auto deadline = barrier_.deadline()) wait = std::min<Clock::duration>(wait, *deadline - now);
      wake_.wait_for(lock, std::clamp<Clock::duration>(wait, Clock::duration::zero(), std::chrono::milliseconds(100)));
    }
    return 0;
  }

  FrameCommand commandFor(const Scene& scene, double scale, double stepFactor) const {
    FrameCommand command;
    // The scene's own camera keys, not liveSceneJson's explicit eye: the orbit's doubles are the
    // ones `vl3 render` computes, so a still equals its image exactly.
    command.scene = onlyKeys(sceneToJson(scene), liveSceneKeys());
    command.width = std::max(1, static_cast<int>(std::lround(scene.width * scale)));
    command.height = std::max(1, static_cast<int>(std::lround(scene.height * scale)));
    command.stepFactor = stepFactor;
    return command;
  }

  void render(const FrameCommand& command, Frame& frame) {
    if (comm_)
      for (int r = 1; r < comm_->size(); ++r) comm_->send(r, kCommandTag, toMessage(command.toJson().dump()));
    renderCommand(driver_, base_, command, frame);
  }

  void stopFollowers(int status) {
    if (!comm_) return;
    FrameCommand stop;
    stop.stop = true;
    stop.status = status;
    for (int r = 1; r < comm_->size(); ++r) comm_->send(r, kCommandTag, toMessage(stop.toJson().dump()));
    comm_->flush();
  }

  void recordCost(const Frame& frame, const FrameCommand& command, double busySeconds) {
    const double pixels = static_cast<double>(command.width) * command.height;
    const double samples = frame.timer.counter("samples");
    if (pixels > 0 && samples > 0) samplesPerPixel_ = samples / pixels * command.stepFactor;
    chooser_.record(pixels, samples, busySeconds);
  }

  // What each rank encodes of a frame: JPEG while the view moves, the still's codecs after, cut
  // at the wall's tiles (at the frame's size) or the whole frame.
  PieceRequest piecesFor(Quality quality, int width, int height) const {
    PieceRequest request;
    const bool interactive = quality == Quality::Interactive;
    if (interactive || options_.still != StillCodec::Png) request.codecs.push_back(kCodecJpeg);
    if (!interactive && options_.still != StillCodec::Jpeg) request.codecs.push_back(kCodecPng);
    request.jpegQuality = interactive ? kInteractiveJpegQuality : kStillJpegQuality;
    request.chroma = interactive ? ChromaSubsampling::Quarter : ChromaSubsampling::Full;
    request.regions =
        options_.wall ? options_.wall->regionsAt(width, height) : std::vector<PixelRect>{{0, 0, width, height}};
    return request;
  }

  // Renders the view for the clients; false after a failure that is not the latest change's.
  bool renderForClients(const Scene& scene, Quality quality, const std::map<int, ReflectedInput>& inputs,
                        const std::map<int, std::shared_ptr<ClientLink>>& clients) {
    QualityChoice choice;
    if (quality == Quality::Interactive)
      choice = chooser_.choose(scene.width, scene.height, samplesPerPixel_, budget_);
    else
      choice.predictedSeconds = chooser_.predict(static_cast<double>(scene.width) * scene.height,
                                                 samplesPerPixel_ * scene.width * scene.height);
    Frame frame;
    const auto start = Clock::now();
    FrameCommand command = commandFor(scene, choice.scale, choice.stepFactor);
    if (!clients.empty()) command.pieces = piecesFor(quality, command.width, command.height);
    std::vector<EncodedPiece> pieces;
    try {
      render(command, frame);
      pieces = joinRegions(std::move(frame.pieces), command.pieces.regions);
    } catch (const Error& e) {
      return recover(scene, e.what());
    }
    {
      std::lock_guard lock(mutex_);
      lastGood_ = scene;
    }
    // The chooser predicts the render thread's whole time: render, composite, encode, gather.
    const double busy = seconds(Clock::now() - start);
    recordCost(frame, command, busy);
    if (clients.empty()) return true;
    for (const char* codec : {kCodecJpeg, kCodecPng}) {
      std::vector<EncodedPiece> mine;
      for (auto& piece : pieces)
        if (piece.codec == codec) mine.push_back(std::move(piece));
      if (!mine.empty()) offer(scene, frame, command, quality, choice, codec, std::move(mine), busy, inputs, clients);
    }
    return true;
  }

  static double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

  void offer(const Scene& scene, const Frame& frame, const FrameCommand& command, Quality quality,
             const QualityChoice& choice, const std::string& codec, std::vector<EncodedPiece> pieces,
             double busySeconds, const std::map<int, ReflectedInput>& inputs,
             const std::map<int, std::shared_ptr<ClientLink>>& clients) {
    auto out = std::make_shared<OutgoingFrame>();
    out->header = {{"seq", ++frameSeq_},
                   {"quality", qualityName(quality)},
                   {"codec", codec},
                   {"frame_width", command.width},
                   {"frame_height", command.height},
                   {"full_width", scene.width},
                   {"full_height", scene.height},
                   {"scale", choice.scale},
                   {"step", scene.step * choice.stepFactor},
                   {"stages", frame.timer.stagesJson()},
                   {"predicted_s", choice.predictedSeconds},
                   {"measured_s", busySeconds},
                   {"samples", frame.timer.counter("samples")},
                   {"encoded_on", scene.encodeOn},
                   {"ranks", driver_.ranks()}};
    out->pieces = std::move(pieces);
    out->inputs = inputs;
    std::shared_ptr<const OutgoingFrame> shared = std::move(out);
    std::lock_guard lock(mutex_);
    for (const auto& [id, client] : clients)
      if (!tiles_.count(id)) client->offerFrame(shared);
    apply(barrier_.offer(shared, Clock::now()));
  }

  // A failed render: the latest change is undone when it caused it; otherwise the server stops.
  bool recover(const Scene& failed, const std::string& why) {
    std::lock_guard lock(mutex_);
    const bool changed = sceneToJson(failed) != sceneToJson(lastGood_);
    const std::string message =
        changed ? "render: " + why + " (the change was undone)" : "render failed, the server stops: " + why;
    for (const auto& [id, client] : clients_) client->sendText(errorMessage(message));
    if (!changed) return false;
    view_ = lastGood_;
    sceneChanged_ = true;
    interaction_.owe(Clock::now());
    return true;
  }

  void renderSnapshot(const Snapshot& snapshot) {
    Frame frame;
    FrameCommand command = commandFor(snapshot.scene, 1.0, 1.0);
    command.pieces.codecs = {kCodecPng};
    command.pieces.regions = {{0, 0, command.width, command.height}};
    std::vector<EncodedPiece> png;
    try {
      render(command, frame);
      png = joinRegions(std::move(frame.pieces), command.pieces.regions);
    } catch (const Error& e) {
      return snapshot.respond({500, "text/plain; charset=utf-8", std::string("render: ") + e.what() + "\n"});
    }
    snapshot.respond({200, "image/png", std::string(png.at(0).bytes.begin(), png.at(0).bytes.end())});
  }

  std::string sceneMessage(const Scene& scene) const {
    const auto& range = driver_.range();
    const auto& dims = driver_.global().dims;
    const glm::dvec3 lo = driver_.global().worldMin(), hi = driver_.global().worldMax();
    json live = liveSceneJson(scene, driver_.global());
    // The function the frames use, the default ramp included, so a saved scene renders alike.
    live["transfer_function"] = sceneTransferFunction(scene, range).toJson();
    return json{{"type", "scene"},
                {"scene", live},
                {"volume",
                 {{"dims", {dims.x, dims.y, dims.z}},
                  {"voxel_type", voxelTypeName(driver_.voxelType())},
                  {"world_min", {lo.x, lo.y, lo.z}},
                  {"world_max", {hi.x, hi.y, hi.z}},
                  {"range", {range.min, range.max}}}},
                {"histogram", {{"min", histogram_.min}, {"max", histogram_.max}, {"counts", histogram_.counts}}},
                {"backend", driver_.backendName()},
                {"ranks", driver_.ranks()},
                {"target_fps", options_.targetFps},
                {"wall", options_.wall ? options_.wall->toJson() : json()},
                {"limits", {{"max_width", options_.limits.maxWidth}, {"max_height", options_.limits.maxHeight}}}}
        .dump(-1, ' ', false, json::error_handler_t::replace);
  }

  void sendStats() {
    for (const auto& [id, client] : clients_) {
      json stats = client->stats();
      stats["type"] = "stats";
      stats["clients"] = clients_.size();
      stats["budget_s"] = budget_;
      if (options_.wall)
        stats["wall"] = {{"tiles", tiles_.size()}, {"swaps", barrier_.swaps()}, {"dropped", barrier_.dropped()}};
      client->sendText(stats.dump());
    }
  }

  FrameDriver& driver_;
  const Scene& base_;
  Communicator* comm_;
  const ServeOptions& options_;
  const std::atomic<bool>& stop_;
  QualityChooser chooser_;
  Histogram histogram_;
  double samplesPerPixel_ = 0;
  double budget_;  // the last interactive frame's (interactiveBudget)
  std::int64_t frameSeq_ = 0;

  // Before the clients: they are Beast's objects and must go while its network thread's
  // context still exists, which the server's destructor ends.
  std::unique_ptr<HttpServer> server_;

  std::mutex mutex_;  // guards what follows; the network thread and the render thread share it
  std::condition_variable wake_;
  Scene view_;
  Scene lastGood_;
  bool sceneChanged_ = false;
  InteractionState interaction_;
  std::map<int, std::shared_ptr<ClientLink>> clients_;
  struct LatestInput {
    std::int64_t seq;
    Clock::time_point arrived;
  };
  std::map<int, LatestInput> inputs_;  // each client's last message, and when it arrived
  std::deque<Snapshot> snapshots_;
  std::map<int, std::shared_ptr<ClientLink>> tiles_;  // the wall's pages, by client id
  WallBarrier barrier_;
};

}  // namespace

json liveSceneJson(const Scene& scene, const Geometry& geometry) {
  json j = sceneToJson(scene);
  for (const char* key : {"out", "timings", "frames"}) j.erase(key);
  const Camera camera = frameCamera(scene.camera, geometry, static_cast<double>(scene.width) / scene.height, 0, 1);
  j["camera"]["eye"] = {camera.eye.x, camera.eye.y, camera.eye.z};
  j["camera"]["target"] = {camera.target.x, camera.target.y, camera.target.z};
  j["camera"]["up"] = {camera.up.x, camera.up.y, camera.up.z};
  if (j.contains("input") && j["input"].is_string()) {
    const std::string input = j["input"].get<std::string>();
    std::error_code ec;
    if (std::filesystem::exists(input, ec)) j["input"] = std::filesystem::absolute(input, ec).string();
  }
  return j;
}

Scene sceneWithQuery(const Scene& scene, const std::map<std::string, std::string>& query, const LiveLimits& limits) {
  const std::set<std::string>& keys = liveSceneKeys();
  Scene changed = scene;
  for (const auto& [name, value] : query) {
    if (name == "token") continue;
    const SceneSetting* row = nullptr;
    for (const auto& setting : sceneSettings())
      if (keys.count(setting.key) && setting.name() == name && setting.parse) row = &setting;
    if (!row || name == "transfer_function" || name == "effects")
      fail("query", "'" + name + "' is not a parameter of this route (camera keys, size, step, ...)");
    row->parse(changed, value, name);
  }
  ClientMessage check;
  check.type = ClientMessageType::Set;
  check.change = json::object();
  return applyClientMessage(changed, check, limits);
}

int serve(FrameDriver& driver, const Scene& scene, Communicator* comm, const ServeOptions& options,
          const std::atomic<bool>& stop, const std::function<void(const std::string&)>& announce) {
  if (comm && comm->rank() != 0) {
    (void)driver.histogram(kHistogramBins);  // rank 0's first collective
    return followCommands(driver, scene, *comm);
  }
  ViewLoop loop(driver, scene, comm, options, stop);
  return loop.run(announce);
}

}  // namespace vl3::serve
