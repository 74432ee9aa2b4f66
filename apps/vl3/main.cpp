// vl3 command line: parses flags with CLI11 into a Scene and runs a subcommand.
// Any vl3::Error becomes one clear line on stderr and exit status 1.
#include <CLI/CLI.hpp>
#include <iostream>
#include <map>
#include <new>
#include <optional>

#include "commands.hpp"
#include "model_cli.hpp"
#include "vl3/error.hpp"
#include "vl3/pipeline/distributed.hpp"
#include "vl3/registry.hpp"
#ifdef VL3_WITH_MPI
#include "vl3/comm/mpi_communicator.hpp"
#endif

namespace {

struct LoaderFlags {
  std::string dims, type, endian, spacing, origin, loader, array, component;
  std::int64_t headerBytes = -1;

  void add(CLI::App& command) {
    command.add_option("--dims", dims, "raw data dimensions X,Y,Z");
    command.add_option("--type", type, "raw voxel type: " + vl3::voxelTypeNames());
    command.add_option("--endian", endian, "raw byte order: little or big");
    command.add_option("--spacing", spacing, "voxel spacing SX,SY,SZ (overrides the header)");
    command.add_option("--origin", origin, "world origin OX,OY,OZ (overrides the header)");
    command.add_option("--header-bytes", headerBytes, "bytes to skip at the start of a raw file");
    command.add_option("--loader", loader, "force a loader by name (see --list-backends)");
    command.add_option("--array,--grid", array,
                       "which array (VTK), grid (OpenVDB), field (AMReX) or DICOM series to read (default: the first "
                       "scalar)");
    command.add_option("--component", component,
                       "for multi-component arrays: an index, x/y/z/w, or magnitude (the default)");
  }

  void apply(vl3::LoadOptions& options) const {
    if (!dims.empty()) options.dims = vl3::parseDims(dims, "--dims");
    if (!type.empty()) {
      options.type = vl3::parseVoxelType(type);
      if (!options.type)
        vl3::fail("--type", "unknown voxel type '" + type + "' (expected " + vl3::voxelTypeNames() + ")");
    }
    if (!endian.empty()) {
      options.endian = vl3::parseEndian(endian);
      if (!options.endian) vl3::fail("--endian", "expected little or big, got '" + endian + "'");
    }
    if (!spacing.empty()) options.spacing = vl3::parseVec3(spacing, "--spacing");
    if (!origin.empty()) options.origin = vl3::parseVec3(origin, "--origin");
    if (headerBytes >= 0) options.headerBytes = headerBytes;
    if (!loader.empty()) options.loader = loader;
    if (!array.empty()) options.array = array;
    if (!component.empty()) options.component = component;
  }
};

}  // namespace

int main(int argc, char** argv) {
#ifdef VL3_WITH_MPI
  // Under mpiexec every rank renders one block; started plainly, vl3 is one rank without MPI.
  std::unique_ptr<vl3::MpiSession> mpi;
  if (vl3::MpiSession::launchedByMpi()) mpi = std::make_unique<vl3::MpiSession>(argc, argv);
#endif
  CLI::App app{"vl3: parallel volume renderer with a performance model"};
  app.require_subcommand(0, 1);
  bool listBackends = false;
  app.add_flag("--list-backends", listBackends, "list every backend and loader, and whether it is available");
  app.set_version_flag("--version", "vl3 0.1.0");

  CLI::App* render = app.add_subcommand("render", "render a scene file and/or flags to PNG");
  std::string sceneFile, input, backend, size, tf, projection, out, timings, background, compositor, radixK;
  std::string interpolation, blendEngine;
  bool compress = false, dryRun = false, densify = false;
  std::string calibration;
  double step = 0, azimuth = 0, elevation = 0, fov = 0, earlyTermination = 0;
  int frames = 0, blocks = 0, threads = 0;
  bool quiet = false;
  bool verbose = false;
  LoaderFlags renderLoader;
  render->add_option("scene", sceneFile, "scene file (JSON); flags override it");
  render->add_option("--input", input, "volume file, or synthetic:NAME:SIZE[:TYPE]");
  renderLoader.add(*render);
  render->add_option("--backend", backend, "auto, reference, tbb, opencl, ... (see --list-backends)");
  render->add_option(
      "--interpolation", interpolation,
      "exact (trilinear arithmetic, default), filtered (the device's texture sampling) or nearest (no blending)");
  // The components' own settings, declared from their folders (compiled in or not).
  std::map<std::string, std::string> componentSettings;
  for (const auto& setting : vl3::builtinRegistries().settings)
    render->add_option(setting.flag, componentSettings[setting.key], setting.help + " [" + setting.owner + "]");
  render->add_option("--size", size, "image size WxH (default 512x512)");
  render->add_option("--step", step, "sample spacing in voxels (default 1)");
  render->add_option("--tf", tf, "transfer function JSON file");
  render->add_option("--azimuth", azimuth, "camera azimuth in degrees");
  render->add_option("--elevation", elevation, "camera elevation in degrees");
  render->add_option("--fov", fov, "vertical field of view in degrees (default 30)");
  render->add_option("--projection", projection, "perspective or orthographic");
  render->add_option("--frames", frames, "render an orbit of N frames, 360/N degrees apart");
  render->add_option("--blocks", blocks, "split the volume into N blocks in this process");
  render->add_option("--threads", threads, "CPU threads per rank for parallel backends (default: all cores)");
  render->add_option("--early-termination", earlyTermination, "stop rays at this opacity (1 disables)");
  render->add_option("--background", background, "background colour R,G,B in [0,1]");
  render->add_option("--out", out, "output PNG (numbered files for several frames)");
  render->add_option("--timings", timings, "write per-frame stage timings as JSON lines");
  render->add_flag("--quiet", quiet, "do not print the timing table");
  render->add_flag("--verbose", verbose, "say which kernel variant (the scene's effect set) each backend ran");
  render->add_option("--compositor", compositor,
                     "under mpiexec: serial-direct-send, parallel-direct-send, binary-swap, radix-k or auto");
  render->add_option("--radix-k", radixK, "radix-k factors, e.g. 4,2 (their product must be the rank count)");
  render->add_flag("--compress", compress, "run-length encode transparent pixels sent between ranks");
  render->add_flag("--densify", densify, "render sparse or AMR data as a dense float32 volume (to compare)");
  render->add_option("--blend-engine", blendEngine, "under mpiexec: where compositors blend, cpu (default) or gl");
  render->add_option("--calibration", calibration,
                     "a 'vl3 model calibrate' file: --compositor auto picks the model's fastest, --dry-run predicts");
  render->add_flag("--dry-run", dryRun,
                   "print the model's per-stage prediction and per-rank memory for this scene and rank count; "
                   "render nothing");

  CLI::App* info =
      app.add_subcommand("info", "print the loader, arrays, dims, type, spacing, origin, range and a histogram");
  std::string infoPath;
  int bins = 16;
  LoaderFlags infoLoader;
  info->add_option("file", infoPath, "volume file or synthetic:NAME:SIZE")->required();
  infoLoader.add(*info);
  info->add_option("--bins", bins, "histogram bins")->check(CLI::Range(1, 4096));

  vl3::app::ModelCli modelCli;
  modelCli.add(app);

  // Under mpiexec every rank parses the same flags (or, launched MPMD, its own): the ranks
  // agree on the outcome, so a bad flag is reported once, by rank 0, naming the ranks.
  vl3::Communicator* ranksComm = nullptr;  // the ranks' communicator under mpiexec, for every subcommand
#ifdef VL3_WITH_MPI
  std::unique_ptr<vl3::MpiCommunicator> mpiComm;
  if (mpi) ranksComm = (mpiComm = std::make_unique<vl3::MpiCommunicator>()).get();
#endif
  const bool isRankZero = !ranksComm || ranksComm->rank() == 0;
  std::optional<int> parsedExit;  // help or version: printed (by rank 0), then exit
  const auto parse = [&] {
    try {
      app.parse(argc, argv);
    } catch (const CLI::Success& e) {
      parsedExit = isRankZero ? app.exit(e) : e.get_exit_code();
    }
  };
  try {
    if (ranksComm)
      vl3::agreeOnPhase(*ranksComm, parse);
    else
      parse();
  } catch (const std::exception& e) {  // CLI::ParseError, or AgreedError carrying one
    if (isRankZero)
      std::cerr << "vl3: error: " << e.what() << "\n(run 'vl3 --help' or 'vl3 render --help' for the flags)\n";
    return 2;
  }
  if (parsedExit) return *parsedExit;

  try {
    // Under mpiexec these print what every rank would print alike: rank 0 alone does.
    if (listBackends) return isRankZero ? vl3::app::listBackends(std::cout) : 0;
    if (const auto code = modelCli.run(ranksComm, std::cout, std::cerr)) return *code;
    if (*info) {
      if (!isRankZero) return 0;
      vl3::LoadOptions options;
      infoLoader.apply(options);
      return vl3::app::info(infoPath, options, bins, std::cout);
    }
    if (*render) {
      vl3::Scene scene;
      // A bad value or an unreadable scene or transfer-function file: agreed like a bad flag.
      const auto assemble = [&] {
        if (!sceneFile.empty()) scene = vl3::readSceneFile(sceneFile, vl3::builtinRegistries().settings);
        if (!input.empty()) scene.input = input;
        renderLoader.apply(scene.load);
        if (!backend.empty()) scene.backend = backend;
        if (!interpolation.empty()) scene.interpolation = vl3::parseInterpolation(interpolation, "--interpolation");
        for (const auto& [key, value] : componentSettings)
          if (!value.empty()) scene.device.set(key, value);
        if (!size.empty()) vl3::parseImageSize(size, scene.width, scene.height, "--size");
        if (render->count("--step")) scene.step = step;
        if (!tf.empty()) scene.transferFunction = vl3::TransferFunction::fromFile(tf);
        if (render->count("--azimuth")) scene.camera.azimuth = azimuth;
        if (render->count("--elevation")) scene.camera.elevation = elevation;
        if (render->count("--fov")) scene.camera.fovY = fov;
        if (!projection.empty()) scene.camera.projection = vl3::parseProjection(projection, "--projection");
        if (render->count("--frames")) scene.frames = frames;
        if (render->count("--blocks")) scene.blocks = blocks;
        if (render->count("--threads")) scene.threads = threads;
        if (render->count("--early-termination")) scene.earlyTermination = earlyTermination;
        if (!background.empty()) scene.background = vl3::parseVec3(background, "--background");
        if (!out.empty()) scene.out = out;
        if (!timings.empty()) scene.timings = timings;
        if (!compositor.empty()) scene.compositor = compositor;
        if (!radixK.empty()) scene.radixK = vl3::parseIntList(radixK, "--radix-k");
        if (compress) scene.compress = true;
        if (densify) scene.densify = true;
        if (!blendEngine.empty()) scene.blendEngine = blendEngine;
        if (!calibration.empty()) scene.calibration = calibration;
      };
      if (ranksComm)
        vl3::agreeOnPhase(*ranksComm, assemble);
      else
        assemble();
      if (dryRun) {
        const int ranks = ranksComm ? ranksComm->size() : 1;
        if (!isRankZero) return 0;
        return vl3::app::dryRun(scene, ranks, std::cout);
      }
      if (scene.out.empty()) scene.out = "vl3.png";
#ifdef VL3_WITH_MPI
      if (mpi) {
        vl3::MpiCommunicator& comm = *mpiComm;
        try {
          return vl3::app::renderDistributed(scene, comm, quiet, std::cout, std::cerr, verbose);
        } catch (const vl3::AgreedError& e) {
          if (comm.rank() == 0) std::cerr << "vl3: error: " << e.what() << "\n";
          return 1;
        } catch (const std::exception& e) {
          // A failure in the middle of an exchange: the other ranks may be waiting on this
          // one, so end them all now rather than hang.
          std::cerr << "vl3: error: rank " << comm.rank() << ": " << e.what() << "\n";
          vl3::MpiSession::abortAll(1);
        }
      }
#endif
      return vl3::app::render(scene, quiet, std::cout, std::cerr, verbose);
    }
    std::cout << app.help();
    return 0;
  } catch (const vl3::AgreedError& e) {
    if (isRankZero) std::cerr << "vl3: error: " << e.what() << "\n";
  } catch (const vl3::Error& e) {
    std::cerr << "vl3: error: " << e.what() << "\n";
  } catch (const std::bad_alloc&) {
    std::cerr << "vl3: error: out of memory (the volume or image is too large for this machine)\n";
  } catch (const std::exception& e) {
    std::cerr << "vl3: error: " << e.what() << "\n";
  }
  return 1;
}
