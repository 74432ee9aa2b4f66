// `--compositor auto` decided by the model: the compositor a calibration predicts fastest
// for the run's volume, image, ranks and first camera.
#include "vl3/model/compositor_choice.hpp"

#include <nlohmann/json.hpp>

#include "vl3/model/model_calibration.hpp"

namespace vl3::model {

namespace {

// --compositor auto with a calibration: the compositor the model predicts fastest for
// this volume, image, rank count and first camera, of those it models. Without one: the
// available one of highest priority. With a calibration, the link --compress auto weighs.
CompositingChoice chooseCompositor(const Registries& registries, const Scene& scene, const Geometry& geometry,
                                   int ranks) {
  if (scene.calibration.empty())
    return {registries.compositors.resolve(scene.compositor, "compositor").name, nullptr, 0};
  const auto calibration = readCalibration(scene.calibration);
  const double link = linkBytesPerSecond(calibration.parameters, ranks);
  if (scene.compositor != "auto")
    return {registries.compositors.resolve(scene.compositor, "compositor").name, nullptr, link};
  const double aspect = static_cast<double>(scene.width) / scene.height;
  // A rank renders with --threads lanes, or all cores when it is 0, as the backends do.
  const auto predictions = predictFrame(
      calibration.parameters, geometry, scene.width, scene.height, scene.step, ranks, lanesPerRank(scene.threads),
      frameCamera(scene.camera, geometry, aspect, 0, scene.frames), scene.compress,
      modelledAmong(registries.compositors.availableNames()), writtenCodec(calibration.parameters, scene.out),
      scene.encodeOn == "root", scene.wire, scene.sharedMemory != "off");
  const auto& best = fastest(predictions);
  nlohmann::json why = {
      {"calibration", scene.calibration}, {"chosen", best.compositor}, {"predicted_total", nlohmann::json::object()}};
  for (const auto& p : predictions) why["predicted_total"][p.compositor] = p.stages.total();
  return {best.compositor, why, link};
}

}  // namespace

CompositorChooser compositorChooser(const Registries& registries, const Scene& scene) {
  return [&registries, &scene](const Geometry& global, int ranks) {
    return chooseCompositor(registries, scene, global, ranks);
  };
}

}  // namespace vl3::model
