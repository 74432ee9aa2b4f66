// Implementation of the shared test helpers; rendering goes through the same
// InProcessBlocks that `vl3 render` uses, so tests exercise the real pipeline.
#include "test_support.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>

#include "vl3/decomposition.hpp"
#include "vl3/io.hpp"
#include "vl3/loaders/synthetic.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3::test {

std::string sharedData(const std::string& relative) {
  const std::string path = std::string(VL3_SHARED_DATA) + "/" + relative;
  if (!std::filesystem::exists(path))
    ADD_FAILURE() << "shared data file missing: " << path << " (tests expect ../shared/data beside the project)";
  return path;
}

std::string testData(const std::string& relative) { return std::string(VL3_TEST_DATA) + "/" + relative; }

std::string temporaryPath(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("vl3-tests-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

CommandResult runCommand(const std::string& command) {
  const std::string outFile = temporaryPath("command_stdout.txt"), errFile = temporaryPath("command_stderr.txt");
  const auto start = std::chrono::steady_clock::now();
  const int status = std::system((command + " >" + outFile + " 2>" + errFile + " </dev/null").c_str());
  CommandResult result;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.out = readTextFile(outFile);
  result.err = readTextFile(errFile);
  return result;
}

Image renderVolume(const std::string& backend, const Volume& volume, const Camera& camera, const TransferFunction& tf,
                   int width, int height, double step, int blocks, double earlyTermination,
                   Interpolation interpolation) {
  StageTimer timer;
  InProcessBlocks renderer(builtinRegistries(), backend, volume, blocks, timer);
  const RenderParams params{&tf, step, earlyTermination, 0, interpolation};
  return renderer.render(camera, params, width, height, timer);
}

Image renderWindowedBlocks(const std::string& backend, const Volume& sparse, const Camera& camera,
                           const TransferFunction& tf, int width, int height, double step, int blocks) {
  const Decomposition decomposition(sparse.dims(), blocks, 1);
  const RenderParams params{&tf, step, 1.0, 0, Interpolation::Exact};
  StageTimer timer;
  Image result(width, height), partial(width, height);
  for (const int id : decomposition.visibilityOrder(camera, sparse.geometry())) {
    const BlockExtent& extent = decomposition.blocks()[static_cast<std::size_t>(id)];
    const Block block{extent, sparseRegion(*sparse.sparse(), extent.dataLo, extent.dataHi), sparse.geometry()};
    EXPECT_LT(block.data.sparse()->pageCount(), sparse.sparse()->pageCount()) << "block " << id << " of " << blocks;
    auto renderer = builtinRegistries().backends.create(backend, "backend");
    renderer->setVolume(block, timer);
    renderer->render(camera, params, partial, timer);
    blendUnder(result, partial);
  }
  return result;
}

Image renderWithEffects(const std::string& backend, const Volume& volume, const Camera& camera,
                        const TransferFunction& tf, const Effects& effects, int width, int height, double step,
                        int blocks, double earlyTermination) {
  StageTimer timer;
  InProcessBlocks renderer(builtinRegistries(), backend, volume, blocks, timer, {}, effects.ghostVoxels(step));
  RenderParams params{&tf, step, earlyTermination, 0, Interpolation::Exact};
  params.effects = &effects;
  return renderer.render(camera, params, width, height, timer);
}

TimedFrame renderTimed(const std::string& backend, const Volume& volume, const Camera& camera,
                       const TransferFunction& tf, double earlyTermination, Interpolation interpolation,
                       const BackendOptions& options, const Effects* effects) {
  TimedFrame frame;
  InProcessBlocks renderer(builtinRegistries(), backend, volume, 1, frame.timer, options,
                           effects ? effects->ghostVoxels(0.8) : 1);
  RenderParams params{&tf, 0.8, earlyTermination, 0, interpolation};
  params.effects = effects;
  frame.image = renderer.render(camera, params, 72, 64, frame.timer);
  return frame;
}

void expectErrorMentioning(const std::function<void()>& action, const std::vector<std::string>& words) {
  try {
    action();
    ADD_FAILURE() << "expected an error mentioning " << words.front();
  } catch (const Error& e) {
    const std::string message = e.what();
    for (const auto& word : words) EXPECT_NE(message.find(word), std::string::npos) << word << " in: " << message;
  }
}

TransferFunction narrowPeak(const ValueRange& range) {
  const double middle = 0.5 * (range.min + range.max), width = 0.05 * (range.max - range.min);
  return TransferFunction({{range.min, {1.0, 0.6, 0.2}}, {range.max, {0.2, 0.4, 1.0}}},
                          {{range.min, 0.0}, {middle - width, 0.0}, {middle, 0.8}, {middle + width, 0.0}}, 1.0);
}

Volume stepAcrossCells(const Index3& dims) {
  Geometry geometry;
  geometry.dims = dims;
  Volume volume(geometry, VoxelType::UInt8);
  std::uint8_t* voxels = volume.mutableVoxels<std::uint8_t>();
  for (std::int64_t i = 0; i < volume.voxelCount(); ++i) voxels[i] = i % dims.x >= 10 ? 255 : 0;
  return volume;
}

void expectSkippingChangesNothingButTheWork(const std::string& backend, const char* walkOff, const std::string& off) {
  const Volume field = deviceTestVolume({64, 60, 50}), step = stepAcrossCells({40, 24, 24});
  const TransferFunction opaqueStep = deviceTestOpaqueStep(), fieldPeak = narrowPeak(computeRange(field)),
                         stepPeak = narrowPeak(computeRange(step));
  Effects preint;
  preint.preIntegrated = true;
  struct Case {
    const char* what;
    const Volume* volume;
    const TransferFunction* tf;
    const Effects* effects;
    double stepVoxels;
    bool skips;
  };
  // Not structured bindings: the render lambda captures them, which clang before 16 refuses.
  for (const Case& scene :
       {Case{"plain", &field, &opaqueStep, nullptr, 0.8, true}, Case{"preint", &field, &fieldPeak, &preint, 3.0, true},
        Case{"preint, step", &step, &stepPeak, &preint, 3.0, true},
        Case{"preint, long steps", &field, &fieldPeak, &preint, 18.0, false}}) {
    double brightest = 0.0;  // over the cameras: some see the step, not all
    for (const NamedCamera& view : standardCameras(scene.volume->geometry())) {
      const std::string where = view.name + ", " + scene.what;
      auto render = [&] {
        TimedFrame frame;
        InProcessBlocks blocks(builtinRegistries(), backend, *scene.volume, 1, frame.timer, {},
                               scene.effects ? scene.effects->ghostVoxels(scene.stepVoxels) : 1);
        RenderParams params{scene.tf, scene.stepVoxels, 0.999};
        params.effects = scene.effects;
        frame.image = blocks.render(view.camera, params, 72, 64, frame.timer);
        return frame;
      };
      const TimedFrame skipping = render();
      EXPECT_EQ(skipping.timer.counter("macrocells_skipped") > 0.0, scene.skips) << where;
      const ScopedEnvironment walkCompiledOut(walkOff, off);
      const TimedFrame plain = render();
      EXPECT_EQ(plain.timer.counter("macrocells_skipped"), 0.0) << where;
      EXPECT_EQ(plain.timer.counter("samples") > skipping.timer.counter("samples"), scene.skips) << where;
      EXPECT_EQ(compareImages(plain.image, skipping.image).maxAbsFloat, 0.0) << where;
      brightest = std::max(brightest, compareImages(plain.image, Image(72, 64)).maxAbsFloat);
    }
    EXPECT_GT(brightest, 0.1) << scene.what << ": nothing rendered";
  }
}

double trilinearAt(const Volume& volume, const glm::dvec3& p) {
  const glm::dvec3 base = glm::floor(p), f = p - base;
  double sum = 0.0;
  for (int k = 0; k < 8; ++k) {
    const glm::dvec3 c(k & 1, (k >> 1) & 1, k >> 2);
    const double w = (c.x ? f.x : 1 - f.x) * (c.y ? f.y : 1 - f.y) * (c.z ? f.z : 1 - f.z);
    if (w == 0.0) continue;  // a corner past the last voxel carries no weight
    const Index3 i = Index3(base + c);
    sum += w * volume.value(i.x, i.y, i.z);
  }
  return sum;
}

Volume deviceTestVolume(const Index3& dims) {
  Volume volume = makeSyntheticVolume("marschner-lobb", dims, VoxelType::UInt16);
  volume.geometry().spacing = {1.0, 0.9, 1.3};
  return volume;
}

TransferFunction deviceTestRamp() { return TransferFunction::ramp(0, 65535, 0.4); }

TransferFunction deviceTestOpaqueStep() {
  return TransferFunction({{0, {0.2, 0.4, 1.0}}, {65535, {1.0, 0.5, 0.2}}},
                          {{0, 0.0}, {26000, 0.0}, {30000, 0.8}, {65535, 0.95}}, std::nullopt);
}

int coveredPixels(const Image& image, float alpha) {
  int covered = 0;
  for (const auto& p : image.pixels()) covered += p.a > alpha;
  return covered;
}

Comparison compareImages(const Image& a, const Image& b) {
  Comparison result;
  const auto bytesA = toRgba8(a, glm::vec3(0.0f));
  const auto bytesB = toRgba8(b, glm::vec3(0.0f));
  double squared = 0.0;
  std::size_t channels = 0;
  for (std::size_t i = 0; i < bytesA.size(); ++i) {
    if (i % 4 == 3) continue;
    const double d = std::abs(double(bytesA[i]) - double(bytesB[i]));
    result.maxAbs8 = std::max(result.maxAbs8, d);
    squared += d * d;
    ++channels;
  }
  std::size_t close = 0;
  for (std::size_t p = 0; p < a.pixelCount(); ++p) {
    bool within = true;
    for (std::size_t c = 0; c < 3; ++c)
      within = within && std::abs(double(bytesA[4 * p + c]) - double(bytesB[4 * p + c])) <= 1.0;
    close += within;
  }
  result.within1 = static_cast<double>(close) / static_cast<double>(a.pixelCount());
  const double mse = squared / static_cast<double>(channels);
  result.psnr = mse == 0.0 ? std::numeric_limits<double>::infinity() : 10.0 * std::log10(255.0 * 255.0 / mse);
  for (std::size_t i = 0; i < a.pixelCount(); ++i)
    for (int c = 0; c < 4; ++c)
      result.maxAbsFloat = std::max(result.maxAbsFloat, double(std::abs(a.pixels()[i][c] - b.pixels()[i][c])));
  return result;
}

std::string budgetViolation(const Comparison& diff, const Budget& budget) {
  std::string broken;
  if (diff.maxAbs8 > budget.maxAbs8)
    broken += " max abs " + std::to_string(diff.maxAbs8) + "/255 > " + std::to_string(budget.maxAbs8) + ";";
  if (diff.within1 < budget.within1)
    broken +=
        " within 1/255 " + std::to_string(100 * diff.within1) + "% < " + std::to_string(100 * budget.within1) + "%;";
  if (diff.psnr < budget.psnr)
    broken += " PSNR " + std::to_string(diff.psnr) + " dB < " + std::to_string(budget.psnr) + " dB;";
  return broken;
}

ScopedEnvironment::ScopedEnvironment(const char* name, const std::string& value) : name_(name) {
  if (const char* old = std::getenv(name)) previous_ = old;
  ::setenv(name, value.c_str(), 1);
}

ScopedEnvironment::~ScopedEnvironment() {
  if (previous_)
    ::setenv(name_, previous_->c_str(), 1);
  else
    ::unsetenv(name_);
}

bool requireBackend(const std::string& name) {
  const auto* entry = builtinRegistries().backends.find(name);
  std::string whyNot = "not registered";
  if (entry && entry->available(whyNot)) return true;
  if (backendRequired(name))
    ADD_FAILURE() << name << " is required (VL3_REQUIRE_BACKENDS) but unavailable: " << whyNot;
  else
    std::cout << "[  SKIPPED ] backend " << name << " unavailable: " << whyNot << "\n";
  return false;
}

std::vector<std::string> compiledBackends() {
  std::vector<std::string> names;
  for (const auto* entry : builtinRegistries().backends.entries())
    if (entry->compiled) names.push_back(entry->name);
  return names;
}

std::vector<std::string> availableBackends() {
  std::vector<std::string> names;
  const bool inTest = ::testing::UnitTest::GetInstance()->current_test_info() != nullptr;
  for (const auto* entry : builtinRegistries().backends.entries()) {
    std::string whyNot;
    if (entry->available(whyNot))
      names.push_back(entry->name);
    else if (inTest && backendRequired(entry->name))
      ADD_FAILURE() << entry->name << " is required (VL3_REQUIRE_BACKENDS) but unavailable: " << whyNot;
  }
  return names;
}

std::string fastestBackend() { return builtinRegistries().backends.resolve("auto", "backend").name; }

bool loaderCompiled(const std::string& name) {
  const auto* entry = builtinRegistries().loaders.find(name);
  return entry && entry->compiled;
}

::testing::AssertionResult showsSomething(const Image& image, int minimumPixels, float alpha) {
  const int covered = coveredPixels(image, alpha);
  if (covered > minimumPixels) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "the image shows almost nothing (" << covered << " pixels over alpha "
                                       << alpha << ", " << minimumPixels
                                       << " needed), so comparing it would prove nothing";
}

bool backendRequired(const std::string& name) {
  const char* list = std::getenv("VL3_REQUIRE_BACKENDS");
  if (!list) return false;
  std::string words(list);
  std::replace(words.begin(), words.end(), ',', ' ');
  for (const auto& required : splitWords(words))
    if (required == name) return true;
  return false;
}

std::vector<NamedCamera> standardCameras(const Geometry& geometry) {
  std::vector<NamedCamera> cameras;
  cameras.push_back({"orbit", orbitCamera(geometry, 30.0, 20.0, 1.0)});
  cameras.push_back({"orbit_back", orbitCamera(geometry, 200.0, -35.0, 1.0)});
  const glm::dvec3 centre = 0.5 * (geometry.worldMin() + geometry.worldMax());
  const glm::dvec3 extent = geometry.worldMax() - geometry.worldMin();
  Camera axis = orbitCamera(geometry, 0.0, 0.0, 1.0, Projection::Orthographic);
  axis.eye = centre - glm::dvec3(2.0 * glm::length(extent), 0.0, 0.0);
  axis.target = centre;
  axis.up = {0.0, 0.0, 1.0};
  cameras.push_back({"ortho_along_x", axis});
  Camera top = orbitCamera(geometry, 0.0, 0.0, 1.0);
  top.eye = centre + glm::dvec3(0.0, 0.0, 3.0 * glm::length(extent));
  top.target = centre;
  top.up = {0.0, 1.0, 0.0};
  cameras.push_back({"perspective_along_minus_z", top});
  Camera inside = orbitCamera(geometry, 0.0, 0.0, 1.0);
  inside.eye = centre + 0.2 * extent * glm::dvec3(1.0, -1.0, 0.5);
  inside.target = geometry.worldMax();
  inside.fovYDegrees = 70.0;
  cameras.push_back({"inside", inside});
  Camera grazing = orbitCamera(geometry, 0.0, 0.0, 1.0);
  grazing.eye = glm::dvec3(centre.x, geometry.worldMin().y - 2.0 * extent.y, geometry.worldMax().z);
  grazing.target = glm::dvec3(centre.x, centre.y, geometry.worldMax().z);
  grazing.fovYDegrees = 40.0;
  cameras.push_back({"grazing_top_face", grazing});
  return cameras;
}

std::vector<std::pair<std::string, TransferFunction>> standardTransferFunctions(const ValueRange& range) {
  const double lo = range.min, hi = range.max > range.min ? range.max : range.min + 1.0;
  std::vector<std::pair<std::string, TransferFunction>> tfs;
  tfs.emplace_back("ramp", TransferFunction::ramp(lo, hi));
  const double cut = lo + 0.4 * (hi - lo);
  tfs.emplace_back("opaque_step",
                   TransferFunction({{lo, {1.0, 0.9, 0.6}}, {hi, {0.9, 0.3, 0.1}}},
                                    {{lo, 0.0}, {cut, 0.0}, {cut + 0.1 * (hi - lo), 0.9}, {hi, 0.95}}, std::nullopt));
  tfs.emplace_back("nearly_transparent", TransferFunction({{lo, {0.2, 0.5, 1.0}}, {hi, {1.0, 0.8, 0.3}}},
                                                          {{lo, 0.0}, {hi, 0.02}}, std::nullopt));
  return tfs;
}

}  // namespace vl3::test
