// Render benchmarks: synthetic 256^3 uint8 at 1024x1024, step 1, an 8-frame orbit, per backend,
// near-transparent and opaque-ish; and sparse against densified data on tbb (issue 7), interleaved.
#include <benchmark/benchmark.h>

#include <fstream>
#include <memory>
#include <thread>

#include "vl3/loader.hpp"
#include "vl3/loaders/synthetic.hpp"
#include "vl3/pipeline/pipeline.hpp"
#include "vl3/pipeline/scene.hpp"
#include "vl3/sparse_field.hpp"

namespace {

using namespace vl3;

constexpr int kFrames = 8;
constexpr int kSide = 1024;

const Volume& volume() {
  static const Volume v = makeSyntheticVolume("field", {256, 256, 256}, VoxelType::UInt8);
  return v;
}

// Opacity never above 0.05 per voxel: rays cross the whole volume, early termination cannot help.
TransferFunction transparentTf() {
  return TransferFunction({{0, {0.1, 0.2, 0.9}}, {128, {0.9, 0.9, 0.9}}, {255, {0.9, 0.2, 0.1}}},
                          {{0, 0.01}, {255, 0.05}}, 1.0);
}

// Empty below mid-range, nearly opaque above: skipping and early termination matter.
TransferFunction opaqueTf() {
  return TransferFunction({{0, {0.1, 0.2, 0.9}}, {255, {0.9, 0.2, 0.1}}},
                          {{0, 0.0}, {150, 0.0}, {170, 0.6}, {255, 0.95}}, 1.0);
}

void renderOrbit(benchmark::State& state, const std::string& backend, const TransferFunction& tf,
                 const Volume& data = volume(), int side = kSide) {
  StageTimer setup;
  InProcessBlocks renderer(builtinRegistries(), backend, data, 1, setup);
  const RenderParams params{&tf, 1.0, 0.999};
  CameraSpec spec;
  int frame = 0;
  StageTimer all;
  for (auto _ : state) {
    StageTimer timer;
    const Camera camera = frameCamera(spec, data.geometry(), 1.0, frame++ % kFrames, kFrames);
    const Image image = renderer.render(camera, params, side, side, timer);
    benchmark::DoNotOptimize(image.pixels().data());
    state.SetIterationTime(timer.total());
    all.merge(timer);
  }
  const double cores = std::max(1u, std::thread::hardware_concurrency());
  const double frames = static_cast<double>(state.iterations());
  const double renderSeconds = all.seconds(stage::render);
  state.counters["samples_per_frame"] = all.counter("samples") / frames;
  state.counters["samples_per_second_per_core"] = all.counter("samples") / renderSeconds / cores;
  state.counters["cores"] = cores;
  for (const auto name : kStageNames)
    if (all.seconds(name) > 0) state.counters["stage_" + std::string(name) + "_s"] = all.seconds(name) / frames;
  state.counters["upload_s_once"] = setup.seconds(stage::upload);
  // Device backends also record their devices' own durations (OpenCL profiling events).
  for (const auto& [name, value] : all.counters())
    if (name.rfind("device_", 0) == 0) state.counters[name + "_per_frame"] = value / frames;
  state.counters["macrocells_skipped_per_frame"] = all.counter("macrocells_skipped") / frames;
  state.counters["rays_terminated_early_per_frame"] = all.counter("rays_terminated_early") / frames;
}

// The inputs of bench/sparse_vs_dense.py, each sparse and densified, with the default ramp at
// 512x512. Run with --benchmark_enable_random_interleaving=true so drift falls on both alike.
void registerSparseBenchmarks() {
  const std::string smoke = "../shared/data/vdb/smoke.vdb";
  for (const std::string& input : {smoke, std::string("synthetic:sparse:512")}) {
    if (input == smoke && !std::ifstream(smoke)) continue;  // run from the project root to include it
    auto sparse = std::make_shared<Volume>(loadVolume(builtinRegistries(), input, {}));
    auto dense = std::make_shared<Volume>(densify(*sparse));
    const TransferFunction tf = sceneTransferFunction(Scene{}, computeRange(*sparse));
    const std::string name = input == smoke ? "smoke" : "sparse512";
    for (const auto& [label, data] : {std::pair{"sparse", sparse}, std::pair{"dense", dense}})
      benchmark::RegisterBenchmark(
          ("render_sparse_vs_dense/" + name + "/" + label).c_str(),
          [data = data, tf](benchmark::State& state) { renderOrbit(state, "tbb", tf, *data, 512); })
          ->Iterations(kFrames)
          ->Repetitions(5)
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond);
  }
}

void registerBenchmarks() {
  for (const auto* entry : builtinRegistries().backends.entries()) {
    std::string whyNot;
    if (entry->name == "reference" || !entry->available(whyNot)) continue;  // reference: minutes per frame
    for (const auto& [label, tf] : {std::pair{"transparent", transparentTf()}, std::pair{"opaque", opaqueTf()}}) {
      benchmark::RegisterBenchmark(
          ("render_256cube_1024/" + entry->name + "/" + label).c_str(),
          [name = entry->name, tf = tf](benchmark::State& state) { renderOrbit(state, name, tf); })
          ->Iterations(kFrames)
          ->Repetitions(3)
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  registerBenchmarks();
  registerSparseBenchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
