// `vl3 model predict|calibrate|validate|ping-pong`: flags parsed here into the option
// structs of model_commands.hpp.
#include "model_cli.hpp"

#include "flag_lists.hpp"
#include "vl3/error.hpp"
#include "vl3/model/model.hpp"
#include "vl3/names.hpp"
#include "vl3/registry.hpp"

namespace vl3::app {
namespace {

std::vector<int> rankList(const std::string& text, const std::string& flag) {
  std::vector<int> ranks;
  for (int n : parseIntList(text, flag)) {
    if (n < 1 || n > 1 << 20) fail(flag, "rank counts must be between 1 and 1048576, got " + std::to_string(n));
    ranks.push_back(n);
  }
  return ranks;
}

std::vector<std::string> compositorList(const std::string& text) {
  std::vector<std::string> names = splitList(text);
  if (names.size() == 1 && names.front() == "all") names = model::modelledCompositors();
  for (const auto& name : names)
    if (!model::modelsCompositor(name))
      fail("--compositors",
           "no model for '" + name + "' (modelled: " + joinedNames(model::modelledCompositors()) + ", or all)");
  return names;
}

}  // namespace

void ModelCli::add(CLI::App& app) {
  model_ = app.add_subcommand("model", "the performance model: predict, calibrate, validate");
  model_->require_subcommand(1);

  predict_ = model_->add_subcommand("predict", "per-stage predictions of strong or weak scaling, as a table and plots");
  predict_->add_option("--machine", predict.machine, "built-in machine description (tukey, the paper's cluster)");
  predict_->add_option("--calibration", predict.calibration, "a calibration file from 'vl3 model calibrate'");
  predict_->add_option("--scaling", predict.setup.scaling, "strong (default) or weak");
  predict_->add_flag("--both", predict.both, "strong and weak scaling");
  predict_->add_option("--volume", volume,
                       "strong: the volume, SIDE or X,Y,Z (default 2048); weak: voxels per rank (default 512)");
  predict_->add_option("--image", image, "strong: the image WxH (default 2048x2048); weak: per rank (512x512)");
  predict_->add_option("--voxel-bytes", predict.setup.voxelBytes, "d_voxel (default: the machine's)");
  predict_->add_option("--step", predict.setup.step, "sample spacing in voxels (default 1)");
  predict_->add_option("--ranks", ranks, "rank counts, e.g. 1,2,4,8 (default 1..128 in powers of two)");
  predict_->add_option("--compositors", compositors,
                       joinedNames(model::modelledCompositors()) + " or all (default: the paper's, " +
                           joinedNames(model::papersCompositors()) + ")");
  predict_->add_option(
      "--refine", predict.refine,
      std::string("refinements beyond the paper: none (default), all, or a list of: ") + model::kRefinementNames);
  predict_->add_option("--codec", predict.setup.codec,
                       std::string("streaming: every frame encoded in this codec, each rank its share (") +
                           model::kModelCodecs + "; default: none)");
  predict_->add_option("--encode-on", encodeOn, "streaming: ranks (default) or root, which encodes after a raw gather");
  predict_->add_option("--plot", predict.plotDir, "write PNG plots (with their data and gnuplot scripts) here");
  predict_->add_flag("--json", predict.json, "print JSON instead of tables");

  calibrate_ = model_->add_subcommand("calibrate", "measure this machine's model parameters per backend");
  calibrate_->add_option("--backends", calibrateBackends, "backends to calibrate (default: every available one)");
  calibrate_->add_option("--out", calibrate.out, "folder for the calibration files (default calibration/)");
  calibrate_->add_option("--from-records", calibrate.records,
                         "fit from these timing files (vl3 render --timings) instead of measuring");
  calibrate_->add_option("--records-backend", calibrate.fitBackend, "the backend those records are of");
  calibrate_->add_option("--lanes", calibrate.lanes, "Frag_GPU of those records (default: this machine's cores)");
  calibrate_->add_flag("--quick", calibrate.quick, "fewer sizes and repetitions");
  calibrate_->add_flag("!--no-network", calibrate.network,
                       "skip the measurements under mpiexec (ping-pong, exchanges, oversubscription)");

  validate_ = model_->add_subcommand("validate", "run strong and weak scaling here and compare with the prediction");
  validate_->add_option("--calibration", validate.calibration, "calibration file (default: measured first)");
  validate_->add_option("--backend", validate.backend, "backend to validate (default tbb)");
  validate_->add_option("--ranks", validateRanks, "rank counts (default 1,2,4,8)");
  validate_->add_option("--compositors", validateCompositors, "compositors (default all)");
  validate_->add_option("--refine", validate.refine, "refinements in the prediction (default all)");
  validate_->add_option("--out", validate.out, "folder for the table, records and plots (default out/validate)");
  validate_->add_option("--frames", validate.frames, "frames per run (default 12; the first 2 warm up)");
  validate_->add_option(
      "--repeats", validate.repeats,
      "rounds over all runs; each run's figure is its median over the rounds (default 3, 2 with --quick)");
  validate_->add_flag("--quick", validate.quick, "smaller runs (under 3 minutes here)");

  pingPong_ = model_->add_subcommand("ping-pong", "under mpiexec -n 2: one-way MPI times over message sizes");
  pingPong_->add_option("--json", pingPongOut, "write the curve here")->required();
  pingPong_->add_flag("--quick", pingPongQuick, "fewer sizes and repetitions");
}

std::optional<int> ModelCli::run(Communicator* comm, std::ostream& out, std::ostream& err) {
  if (!model_ || !*model_) return std::nullopt;
  if (*predict_) {
    if (!volume.empty()) {
      // One side for a cube, or X,Y,Z as --dims takes them.
      const bool cube = volume.find(',') == std::string::npos;
      predict.setup.volume = cube ? Index3(parseIntList(volume, "--volume").front()) : parseDims(volume, "--volume");
      if (predict.setup.volume.x < 1) fail("--volume", "every side must be at least 1");
    }
    if (!image.empty()) parseImageSize(image, predict.setup.width, predict.setup.height, "--image");
    if (!(predict.setup.step > 0)) fail("--step", "must be positive");
    if (!ranks.empty()) predict.ranks = rankList(ranks, "--ranks");
    if (!compositors.empty()) predict.compositors = compositorList(compositors);
    if (encodeOn != "ranks" && encodeOn != "root")
      fail("--encode-on", "expected ranks or root, got '" + encodeOn + "'");
    if (encodeOn == "root" && predict.setup.codec.empty()) fail("--encode-on", "only with --codec");
    predict.setup.encodeOnRoot = encodeOn == "root";
    return modelPredict(predict, out);
  }
  if (*calibrate_) {
    if (!calibrateBackends.empty()) calibrate.backends = splitList(calibrateBackends);
    return modelCalibrate(calibrate, out, err);
  }
  if (*validate_) {
    if (!validateRanks.empty()) validate.ranks = rankList(validateRanks, "--ranks");
    if (!validateCompositors.empty()) validate.compositors = compositorList(validateCompositors);
    if (validate.repeats == 0) validate.repeats = validate.quick ? 2 : 3;
    if (validate.repeats < 1) fail("--repeats", "at least 1");
    if (validate.frames <= static_cast<int>(kWarmUpFrames))
      fail("--frames", "at least " + std::to_string(kWarmUpFrames + 1) + " (the first " +
                           std::to_string(kWarmUpFrames) + " warm up, frame 0 carries the upload)");
    return modelValidate(validate, out, err);
  }
  if (*pingPong_) {
    if (!comm || comm->size() < 2)
      fail("vl3 model ping-pong", "run it under mpiexec with at least 2 ranks (mpiexec -n 2 vl3 model ping-pong ...)");
    return modelPingPong(*comm, pingPongOut, pingPongQuick, out);
  }
  return std::nullopt;
}

}  // namespace vl3::app
