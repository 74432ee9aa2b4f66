// The limits docs/performance.md sets the tbb paths against, each measured on one core by a
// small loop: reading memory, gathering voxels, trilinear sampling alone, sampling with the
// table lookup and front-to-back blend (the march itself, without rays, cells or threads).
#include <benchmark/benchmark.h>
#include <immintrin.h>

#include <cstdint>
#include <numeric>
#include <vector>

#include "simd_march.hpp"
#include "vl3/volume.hpp"

namespace {

using namespace vl3;
using namespace vl3::tbb_backend;

constexpr int kSide = 256;  // the 256^3 uint8 volume of the scene

const std::vector<std::uint8_t>& voxels() {
  static const std::vector<std::uint8_t> data = [] {
    std::vector<std::uint8_t> v(static_cast<std::size_t>(kSide) * kSide * kSide);
    std::uint32_t state = 1;
    for (auto& x : v) x = static_cast<std::uint8_t>((state = state * 1664525u + 1013904223u) >> 24);
    return v;
  }();
  return data;
}

SimdLayout layout() {
  Volume shape(Geometry{{kSide, kSide, kSide}, {1, 1, 1}, {0, 0, 0}}, VoxelType::UInt8);
  return simdLayout(shape);
}

// A 256-entry thin table (alpha 0.002): rays cross the whole volume, as the transparent scene.
const std::vector<float>& table() {
  static const std::vector<float> entries = [] {
    std::vector<float> e(4 * 257);
    for (int i = 0; i < 257; ++i) {
      const float a = 0.002f * static_cast<float>(i) / 256.0f;
      e[4 * i] = e[4 * i + 1] = e[4 * i + 2] = 0.5f * a;
      e[4 * i + 3] = a;
    }
    return e;
  }();
  return entries;
}

// Rays from one face to the other, slightly oblique, as a camera's rays cross the lattice.
struct Ray {
  float start[3], delta[3];
  std::int64_t count;
};

std::vector<Ray> rays() {
  std::vector<Ray> list;
  for (int i = 0; i < 64; ++i) {
    const float y = 8.0f + 3.7f * static_cast<float>(i);
    list.push_back({{0.0f, y, 20.0f + 0.5f * static_cast<float>(i)}, {1.0f, 0.013f, 0.021f}, kSide - 2});
  }
  return list;
}

// One core reading memory it does not cache (256 MiB): the DRAM bound a voxel read meets.
void BM_ReadBandwidth(benchmark::State& state) {
  std::vector<std::uint64_t> data(std::size_t{32} << 20, 1);
  for (auto _ : state) benchmark::DoNotOptimize(std::accumulate(data.begin(), data.end(), std::uint64_t{0}));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * data.size() * sizeof(std::uint64_t)));
}
BENCHMARK(BM_ReadBandwidth)->Unit(benchmark::kMillisecond);

// Trilinear sampling alone (the AVX2 group sampler): positions, four paired gathers, blends.
void BM_SampleAlone(benchmark::State& state) {
  const SimdLayout l = layout();
  const auto list = rays();
  const TableView t{table().data(), 0.0f, 1.0f, 255.0f};
  SampleGroup group;
  std::int64_t samples = 0;
  for (auto _ : state)
    for (const Ray& ray : list)
      for (std::int64_t j = 0; j + 8 <= ray.count; j += 8) {
        sampleGroup(voxels().data(), l, ray.start, ray.delta, static_cast<float>(j), t.lo, t.scale, t.last, group);
        benchmark::DoNotOptimize(group);
        samples += 8;
      }
  state.counters["samples/s"] = benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SampleAlone)->Unit(benchmark::kMillisecond);

// The march: sampling, the table lookup and the front-to-back blend, on each SIMD path.
template <bool Wide>
void BM_March(benchmark::State& state) {
  if (!cpuRuns(Wide ? SimdIsa::Avx512 : SimdIsa::Avx2)) {
    state.SkipWithError("this CPU lacks the path");
    return;
  }
  const SimdLayout l = layout();
  const auto list = rays();
  const TableView t{table().data(), 0.0f, 1.0f, 255.0f};
  std::int64_t samples = 0;
  for (auto _ : state)
    for (const Ray& ray : list) {
      RayState ray_state;
      std::int64_t first = 0;
      if (Wide)
        marchRun16(voxels().data(), l, ray.start, ray.delta, first, ray.count - 1, t, 0.0f, ray_state);
      else
        marchRun(voxels().data(), l, ray.start, ray.delta, first, ray.count - 1, t, 0.0f, ray_state);
      benchmark::DoNotOptimize(ray_state);
      samples += ray_state.taken;
    }
  state.counters["samples/s"] = benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_March<false>)->Name("BM_March/avx2")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_March<true>)->Name("BM_March/avx512")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
