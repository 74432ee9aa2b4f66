// Shared helpers for vl3's tests: rendering through the registry, image
// comparison metrics, standard cameras and the paths of the real data.
#pragma once
#include <gtest/gtest.h>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "vl3/loaders/sparse_loader.hpp"
#include "vl3/pipeline/pipeline.hpp"
#include "vl3/registry.hpp"

namespace vl3::test {

std::string sharedData(const std::string& relative);  // fails the test if ../shared/data is missing
std::string testData(const std::string& relative);
std::string temporaryPath(const std::string& name);

// Runs a shell command with stdin closed; stdout and stderr are captured.
struct CommandResult {
  int exitCode = -1;  // 128 + signal when killed by one
  std::string out, err;
  double seconds = 0;
};
CommandResult runCommand(const std::string& command);

// Renders with `backend`, split into `blocks` blocks blended in visibility order.
Image renderVolume(const std::string& backend, const Volume& volume, const Camera& camera, const TransferFunction& tf,
                   int width, int height, double step = 1.0, int blocks = 1, double earlyTermination = 0.999,
                   Interpolation interpolation = Interpolation::Exact);

// A sparse volume split into `blocks` blocks as MPI ranks hold them: each block its own
// window of the field (sparseRegion), so backends sample it relative to the window's origin.
// Each block's window must have fewer pages than the whole field (checked).
Image renderWindowedBlocks(const std::string& backend, const Volume& sparse, const Camera& camera,
                           const TransferFunction& tf, int width, int height, double step, int blocks);

// renderVolume with the scene effects `effects` (blocks get the ghost layers they need).
Image renderWithEffects(const std::string& backend, const Volume& volume, const Camera& camera,
                        const TransferFunction& tf, const Effects& effects, int width, int height, double step = 1.0,
                        int blocks = 1, double earlyTermination = 0.999);

// One render of a volume on one block (72x64 pixels, step 0.8) with its stage timer:
// what the device backends' own tests look at.
struct TimedFrame {
  Image image;
  StageTimer timer;
};
TimedFrame renderTimed(const std::string& backend, const Volume& volume, const Camera& camera,
                       const TransferFunction& tf, double earlyTermination = 0.999,
                       Interpolation interpolation = Interpolation::Exact, const BackendOptions& options = {},
                       const Effects* effects = nullptr);
// Runs `action`, which must throw vl3::Error with every one of `words` in its message.
void expectErrorMentioning(const std::function<void()>& action, const std::vector<std::string>& words);

// The trilinear interpolant of a volume at index position p (inside it), in double.
double trilinearAt(const Volume& volume, const glm::dvec3& p);

// The anisotropic uint16 Marschner-Lobb volume those tests use, and its ramp.
Volume deviceTestVolume(const Index3& dims);
TransferFunction deviceTestRamp();
// Empty below 40% of the uint16 range, nearly opaque above: most macro-cells skip.
TransferFunction deviceTestOpaqueStep();
// Opacity only in a narrow peak at the middle of `range` (a tenth of it wide): pre-integrated
// segments that cross it differ most from plain samples.
TransferFunction narrowPeak(const ValueRange& range);
// A uint8 block that steps from 0 (x up to 9) to 255 (x from 10): the macro-cells at x 0 and 2
// hold one value each, the one between both, so the plain classification skips the two outer
// cells while pre-integrated segments from them into the middle cell cross every value.
Volume stepAcrossCells(const Index3& dims);
// A device backend's empty-space skipping against the same scenes with its walk compiled out
// (environment variable `walkOff` set to `off`), on every standard camera: the walk skips cells,
// and the image is the one without it, bit for bit. Plain rays; pre-integrated rays (whose
// cells are classified by the pre-integrated table) through a narrow peak at 3 voxels a step,
// on a field and on stepAcrossCells, whose outer cells the plain classification would skip
// though segments from them cross the peak; and at 18 voxels a step, where they must skip
// nothing: on deviceTestVolume (spacing 1, 0.9, 1.3) no view's step stays within the cells
// around on every axis.
void expectSkippingChangesNothingButTheWork(const std::string& backend, const char* walkOff, const std::string& off);

struct Comparison {
  double maxAbs8 = 0.0;      // largest 8-bit channel difference (RGB over black)
  double psnr = 0.0;         // dB, on the 8-bit RGB image; infinity when identical
  double maxAbsFloat = 0.0;  // largest float channel difference (RGBA, premultiplied)
  double within1 = 0.0;      // fraction of pixels whose 8-bit RGB channels all differ by <= 1
};

// A float backend's error budget against the reference (conformance suite).
struct Budget {
  double maxAbs8 = 2.0;
  double within1 = 0.999;
  double psnr = 50.0;
};
// Failure text naming what broke the budget, or "" when within it.
std::string budgetViolation(const Comparison& diff, const Budget& budget);
Comparison compareImages(const Image& a, const Image& b);
// Pixels whose alpha exceeds `alpha`.
int coveredPixels(const Image& image, float alpha = 0.01f);
// The one guard before images are compared: more than `minimumPixels` pixels over `alpha`,
// else a failure saying the comparison would prove nothing. ASSERT_TRUE(showsSomething(...)).
::testing::AssertionResult showsSomething(const Image& image, int minimumPixels, float alpha = 0.01f);

// Named cameras for a volume: an orbit view, a view exactly along +X (orthographic),
// one along -Z (perspective), a grazing view and one from inside the volume.
struct NamedCamera {
  std::string name;
  Camera camera;
};
std::vector<NamedCamera> standardCameras(const Geometry& geometry);

// The transfer functions conformance runs with: the default ramp, a near-opaque step
// and a nearly transparent one.
std::vector<std::pair<std::string, TransferFunction>> standardTransferFunctions(const ValueRange& range);

// Sets an environment variable for the scope of a test (device backends read their
// testing aids at each use), restoring the previous state.
class ScopedEnvironment {
 public:
  ScopedEnvironment(const char* name, const std::string& value);
  ~ScopedEnvironment();
  ScopedEnvironment(const ScopedEnvironment&) = delete;
  ScopedEnvironment& operator=(const ScopedEnvironment&) = delete;

 private:
  const char* name_;
  std::optional<std::string> previous_;
};

// Skips the test (or fails it, when VL3_REQUIRE_BACKENDS names the backend) unless the
// backend can run here; true when it can.
bool requireBackend(const std::string& name);

// The backends compiled into this build (the reference among them), whether or not they can
// run here: what parameterised suites instantiate over, each instance calling requireBackend.
std::vector<std::string> compiledBackends();
// The registered backends that can run here (the reference among them). Called in a test, a
// backend that VL3_REQUIRE_BACKENDS names and that cannot run fails the test, so a loop over
// these never shrinks silently (the unit test RequiredBackends.RunHere guards the rest).
std::vector<std::string> availableBackends();
// The backend `--backend auto` picks: what suites about something else (compositing) render with.
std::string fastestBackend();
// Whether a loader was compiled into this build (suites over several formats skip the others).
bool loaderCompiled(const std::string& name);

// The backends a test must not skip (VL3_REQUIRE_BACKENDS=tbb,opencl, set by the setup script).
bool backendRequired(const std::string& name);

}  // namespace vl3::test
