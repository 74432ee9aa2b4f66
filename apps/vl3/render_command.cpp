// `vl3 render`: flags into a Scene (over a scene file), then the frame loop through the
// single-process or the per-rank driver.
#include "render_command.hpp"

#include <iostream>

#include "commands.hpp"
#include "vl3/error.hpp"
#include "vl3/pipeline/distributed.hpp"
#include "vl3/registry.hpp"

namespace vl3::app {

void RenderCommand::add(CLI::App& app) {
  command_ = app.add_subcommand("render", "render a scene file and/or flags to PNG");
  command_->add_option("scene", sceneFile, "scene file (JSON); flags override it");
  command_->add_option("--input", input, "volume file, or synthetic:NAME:SIZE[:TYPE]");
  renderLoader.add(*command_);
  command_->add_option("--backend", backend, "auto, reference, tbb, opencl, ... (see --list-backends)");
  command_->add_option(
      "--interpolation", interpolation,
      "exact (trilinear arithmetic, default), filtered (the device's texture sampling) or nearest (no blending)");
  // The components' own settings, declared from their folders (compiled in or not).
  for (const auto& setting : builtinRegistries().settings)
    command_->add_option(setting.flag, componentSettings[setting.key], setting.help + " [" + setting.owner + "]");
  command_->add_option("--size", size, "image size WxH (default 512x512)");
  command_->add_option("--step", step, "sample spacing in voxels (default 1)");
  command_->add_option("--tf", tf, "transfer function JSON file");
  command_->add_option("--azimuth", azimuth, "camera azimuth in degrees");
  command_->add_option("--elevation", elevation, "camera elevation in degrees");
  command_->add_option("--fov", fov, "vertical field of view in degrees (default 30)");
  command_->add_option("--projection", projection, "perspective or orthographic");
  command_->add_option("--frames", frames, "render an orbit of N frames, 360/N degrees apart");
  command_->add_option("--blocks", blocks, "split the volume into N blocks in this process");
  command_->add_option("--threads", threads, "CPU threads per rank for parallel backends (default: all cores)");
  command_->add_option("--early-termination", earlyTermination, "stop rays at this opacity (1 disables)");
  command_->add_option("--background", background, "background colour R,G,B in [0,1]");
  command_->add_option("--out", out, "output PNG (numbered files for several frames)");
  command_->add_option("--timings", timings, "write per-frame stage timings as JSON lines");
  command_->add_flag("--quiet", quiet, "do not print the timing table");
  command_->add_flag("--verbose", verbose, "say which kernel variant (the scene's effect set) each backend ran");
  command_->add_option("--compositor", compositor,
                       "under mpiexec: " + builtinRegistries().compositors.names() + " or auto");
  command_->add_option("--radix-k", radixK, "radix-k factors, e.g. 4,2 (their product must be the rank count)");
  command_->add_flag("--compress", compress, "run-length encode transparent pixels sent between ranks");
  command_->add_flag("--densify", densify, "render sparse or AMR data as a dense float32 volume (to compare)");
  command_->add_option("--blend-engine", blendEngine, "under mpiexec: where compositors blend, cpu (default) or gl");
  command_->add_option("--calibration", calibration,
                       "a 'vl3 model calibrate' file: --compositor auto picks the model's fastest, --dry-run predicts");
  command_->add_flag("--dry-run", dryRun,
                     "print the model's per-stage prediction and per-rank memory for this scene and rank count; "
                     "render nothing");
}

int RenderCommand::run(Communicator* ranks, const std::function<void(int)>& abortAll) {
  Scene scene;
  // A bad value or an unreadable scene or transfer-function file: agreed like a bad flag.
  const auto assemble = [&] {
    if (!sceneFile.empty()) scene = readSceneFile(sceneFile, builtinRegistries().settings);
    if (!input.empty()) scene.input = input;
    renderLoader.apply(scene.load);
    if (!backend.empty()) scene.backend = backend;
    if (!interpolation.empty()) scene.interpolation = parseInterpolation(interpolation, "--interpolation");
    for (const auto& [key, value] : componentSettings)
      if (!value.empty()) scene.device.set(key, value);
    if (!size.empty()) parseImageSize(size, scene.width, scene.height, "--size");
    if (command_->count("--step")) scene.step = step;
    if (!tf.empty()) scene.transferFunction = TransferFunction::fromFile(tf);
    if (command_->count("--azimuth")) scene.camera.azimuth = azimuth;
    if (command_->count("--elevation")) scene.camera.elevation = elevation;
    if (command_->count("--fov")) scene.camera.fovY = fov;
    if (!projection.empty()) scene.camera.projection = parseProjection(projection, "--projection");
    if (command_->count("--frames")) scene.frames = frames;
    if (command_->count("--blocks")) scene.blocks = blocks;
    if (command_->count("--threads")) scene.threads = threads;
    if (command_->count("--early-termination")) scene.earlyTermination = earlyTermination;
    if (!background.empty()) scene.background = parseVec3(background, "--background");
    if (!out.empty()) scene.out = out;
    if (!timings.empty()) scene.timings = timings;
    if (!compositor.empty()) scene.compositor = compositor;
    if (!radixK.empty()) scene.radixK = parseIntList(radixK, "--radix-k");
    if (compress) scene.compress = true;
    if (densify) scene.densify = true;
    if (!blendEngine.empty()) scene.blendEngine = blendEngine;
    if (!calibration.empty()) scene.calibration = calibration;
  };
  if (ranks)
    agreeOnPhase(*ranks, assemble);
  else
    assemble();
  if (dryRun) {
    if (ranks && ranks->rank() != 0) return 0;
    return app::dryRun(scene, ranks ? ranks->size() : 1, std::cout);
  }
  if (scene.out.empty()) scene.out = "vl3.png";
  if (ranks) {
    Communicator& comm = *ranks;
    try {
      return app::renderDistributed(scene, comm, quiet, std::cout, std::cerr, verbose);
    } catch (const AgreedError& e) {
      if (comm.rank() == 0) std::cerr << "vl3: error: " << e.what() << "\n";
      return 1;
    } catch (const std::exception& e) {
      // A failure in the middle of an exchange: the other ranks may be waiting on this
      // one, so end them all now rather than hang.
      std::cerr << "vl3: error: rank " << comm.rank() << ": " << e.what() << "\n";
      abortAll(1);
      return 1;
    }
  }
  return app::render(scene, quiet, std::cout, std::cerr, verbose);
}

}  // namespace vl3::app
