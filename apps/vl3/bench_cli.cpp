// `vl3 bench backends|effects|accuracy`: flags parsed here into the option structs of
// model_commands.hpp.
#include "bench_cli.hpp"

#include "flag_lists.hpp"
#include "vl3/error.hpp"
#include "vl3/registry.hpp"

namespace vl3::app {

void BenchCli::add(CLI::App& app) {
  bench.scene.frames = 5;
  bench_ = app.add_subcommand("bench", "benchmarks users run: the same scene across backends");
  bench_->require_subcommand(1);
  benchBackends_ = bench_->add_subcommand(
      "backends",
      "a scene on every available backend (under mpiexec: every compositor): stage medians, samples/s, "
      "calibrated parameters");
  benchBackends_->add_option("scene", benchScene, "scene file (JSON); flags override it");
  benchBackends_->add_option("--input", benchInput, "volume file or synthetic:NAME:SIZE (default synthetic:field:128)");
  benchBackends_->add_option("--size", benchSize, "image WxH (default 512x512)");
  benchBackends_->add_option("--frames", bench.scene.frames, "frames per backend (default 5; frames 0 and 1 warm up)");
  benchBackends_->add_option("--threads", bench.scene.threads, "CPU threads per rank (default: all cores)");
  benchBackends_->add_option("--backends", benchBackendList, "backends to compare (default: every available one)");
  benchBackends_->add_option("--calibrations", bench.calibrations,
                             "folder of calibration files for the parameter rows (default calibration/)");
  benchBackends_->add_flag("--json", bench.json, "print JSON instead of the table");

  auto addQuality = [&](CLI::App* command) {
    command->add_option("scene", qualityScene, "scene file (JSON); flags override it");
    command->add_option("--input", qualityInput,
                        "volume file or synthetic:NAME:SIZE (default synthetic:marschner-lobb:64)");
    command->add_option("--size", qualitySize, "image WxH (default 256x256)");
    command->add_option("--frames", quality.frames, "frames per setting (default 4; the first warms up)");
    command->add_option("--backends", qualityBackends, "backends (default: every available one)");
  };
  benchEffects_ = bench_->add_subcommand("effects", "the cost of each effect against the same scene without it");
  addQuality(benchEffects_);
  benchEffects_->add_option("--repeats", quality.repeats, "alternating rounds (default 3)");
  benchEffects_->add_option("--json", quality.json, "also write the rows as JSON here");
  benchAccuracy_ =
      bench_->add_subcommand("accuracy",
                             "error against a converged reference and time per frame, over step, interpolation, early "
                             "termination, pre-integration, jitter and partial-image precision");
  addQuality(benchAccuracy_);
  benchAccuracy_->add_option("--out", quality.out,
                             "folder for accuracy.csv, accuracy.md and plots (default out/accuracy)");
}

std::optional<int> BenchCli::run(Communicator* comm, std::ostream& out, std::ostream& err) {
  if (*benchEffects_ || *benchAccuracy_) {
    if (!qualityScene.empty()) {
      quality.scene = readSceneFile(qualityScene, builtinRegistries().settings);
    } else {
      quality.scene.width = quality.scene.height = 256;
    }
    if (!qualityInput.empty()) quality.scene.input = qualityInput;
    if (quality.scene.input.empty()) quality.scene.input = "synthetic:marschner-lobb:64";
    if (!qualitySize.empty()) parseImageSize(qualitySize, quality.scene.width, quality.scene.height, "--size");
    if (quality.frames < 2) fail("--frames", "at least 2 (the first warms up)");
    if (quality.repeats < 1) fail("--repeats", "at least 1");
    if (!qualityBackends.empty()) quality.backends = splitList(qualityBackends);
    return *benchEffects_ ? benchEffects(quality, out, err) : benchAccuracy(quality, out, err);
  }
  if (*benchBackends_) {
    const int frames = bench.scene.frames, threads = bench.scene.threads;
    if (!benchScene.empty()) bench.scene = readSceneFile(benchScene, builtinRegistries().settings);
    if (benchScene.empty() || benchBackends_->count("--frames")) bench.scene.frames = frames;
    if (benchBackends_->count("--threads")) bench.scene.threads = threads;
    if (!benchInput.empty()) bench.scene.input = benchInput;
    if (bench.scene.input.empty()) bench.scene.input = "synthetic:field:128";
    if (!benchSize.empty()) parseImageSize(benchSize, bench.scene.width, bench.scene.height, "--size");
    if (bench.scene.frames < 1) fail("--frames", "at least 1");
    if (!benchBackendList.empty()) bench.backends = splitList(benchBackendList);
    return benchBackends(bench, comm && comm->size() > 1 ? comm : nullptr, out, err);
  }
  return std::nullopt;
}

}  // namespace vl3::app
