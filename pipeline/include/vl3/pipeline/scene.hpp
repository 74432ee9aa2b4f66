// A scene: what to load, how to see it and how to render it. Read from a JSON
// scene file (unknown keys are errors naming the key) and overridden by CLI flags.
#pragma once
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "vl3/camera.hpp"
#include "vl3/loader.hpp"
#include "vl3/parse.hpp"
#include "vl3/render/effects.hpp"
#include "vl3/render/transfer_function.hpp"
#include "vl3/renderer.hpp"

namespace vl3 {

struct CameraSpec {
  Projection projection = Projection::Perspective;
  double azimuth = 30.0;
  double elevation = 20.0;
  double fovY = 30.0;
  double nearDistance = 0.0;
  // An explicit eye/target/up replaces the orbit framing.
  std::optional<glm::dvec3> eye, target, up;
  std::optional<double> orthoHeight;
  // Look straight along the volume's thinnest axis (a one-slice volume's normal). Unset: so for
  // a slab (a one-slice volume as vl3 reads it) under the default orbit, not otherwise.
  std::optional<bool> slice;
};

struct Scene {
  std::string input;
  LoadOptions load;
  std::optional<TransferFunction> transferFunction;
  CameraSpec camera;
  int width = 512;
  int height = 512;
  double step = 1.0;
  double earlyTermination = 0.999;
  Interpolation interpolation = Interpolation::Exact;
  Effects effects;  // the scene file's "effects"
  std::string backend = "auto";
  BackendOptions device;  // the components' own settings (--cl-device, ...); ranks may choose differently
  int frames = 1;
  int blocks = 1;
  int threads = 0;  // per rank; 0 = all cores
  glm::dvec3 background{0.0, 0.0, 0.0};
  std::string compositor = "auto";  // distributed runs only; auto: the model's fastest when calibrated
  std::string calibration;          // a `vl3 model calibrate` file: auto compositor, --dry-run
  std::vector<int> radixK;          // radix-k factors (empty: default)
  // Run-length encode transparent spans between ranks: on, off, or unset (where the model
  // says the bytes saved outweigh the encoding).
  std::optional<bool> compress;
  std::string wire = "auto";  // partial images between ranks: float32, half, rgba8, or auto
  // Ranks on one node read each other's partial images in place (auto) or always send them (off).
  std::string sharedMemory = "auto";
  bool densify = false;             // render sparse data as a dense float32 volume (for comparison)
  std::string blendEngine = "cpu";  // where compositors blend: cpu or gl
  std::string encodeOn = "ranks";   // where frames are encoded: ranks (each its share) or root
  std::string out;
  std::string timings;
};

// Reads a scene file; relative paths inside it resolve against the file's folder.
// `settings`: the components' own keys (Registries::settings), accepted beside the scene's.
Scene readSceneFile(const std::string& path, const SettingSpecs& settings);
Scene sceneFromJson(const nlohmann::json& json, const std::string& source, const std::string& baseDir,
                    const SettingSpecs& settings);

// Applies `change`, in a scene file's syntax, to `scene`: only the settings whose keys `allowed`
// names ("step", "camera.azimuth") may appear, any other key is an error naming it, and on an
// error `scene` is left as it was. Relative paths resolve against nothing (the working folder).
void applySceneChange(Scene& scene, const nlohmann::json& change, const std::string& source,
                      const std::set<std::string>& allowed);

// Reads the scene's "effects" object (unknown keys are errors naming them).
Effects effectsFromJson(const nlohmann::json& json, const std::string& source);
nlohmann::json effectsToJson(const Effects& effects);

// Every setting of a scene as a scene file writes it (sceneFromJson reads it back), but the
// components' own, which ranks may choose differently; ranks compare it to detect differing scenes.
nlohmann::json sceneToJson(const Scene& scene);

// The scene's transfer function, or the default ramp over the data's range.
TransferFunction sceneTransferFunction(const Scene& scene, const ValueRange& range);

// The render parameters a scene asks for, with `tf` as its transfer function.
RenderParams renderParams(const Scene& scene, const TransferFunction& tf);

// The camera of frame `frame` of `frames` (an orbit 360/frames degrees apart).
Camera frameCamera(const CameraSpec& spec, const Geometry& geometry, double aspect, int frame, int frames);

}  // namespace vl3
