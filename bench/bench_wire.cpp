// The blend's own memory cost, warm and alone: one strip of N = 2 at 1024² (512 K pixels) copied
// as a first layer, a half piece blended under it and a half piece placed, as compositing does.
#include <benchmark/benchmark.h>

#include <vector>

#include "vl3/image.hpp"
#include "vl3/wire.hpp"

namespace {

using namespace vl3;

constexpr std::size_t kPixels = 512 * 1024;

struct Strip {
  std::vector<Rgba> own = std::vector<Rgba>(kPixels, Rgba(0.1f, 0.2f, 0.3f, 0.4f));
  std::vector<Rgba> out = std::vector<Rgba>(kPixels);
  std::vector<std::byte> half = std::vector<std::byte>(kPixels * wireBytesPerPixel(WireFormat::Half));
  Strip() { encodeWire(own.data(), kPixels, WireFormat::Half, half.data()); }
};

void setBytes(benchmark::State& state, std::size_t bytesPerPixel) {
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * kPixels * bytesPerPixel));
}

void BM_CopyOwnRows(benchmark::State& state) {
  Strip strip;
  for (auto _ : state) {
    decodeWire(reinterpret_cast<const std::byte*>(strip.own.data()), kPixels, WireFormat::Float32, strip.out.data());
    benchmark::ClobberMemory();
  }
  setBytes(state, 32);  // 16 read, 16 written
}

void BM_BlendHalfUnder(benchmark::State& state) {
  Strip strip;
  for (auto _ : state) {
    blendUnderWire(strip.out.data(), strip.half.data(), kPixels, WireFormat::Half);
    benchmark::ClobberMemory();
  }
  setBytes(state, 40);  // 16 + 8 read, 16 written
}

void BM_PlaceHalf(benchmark::State& state) {
  Strip strip;
  for (auto _ : state) {
    decodeWire(strip.half.data(), kPixels, WireFormat::Half, strip.out.data());
    benchmark::ClobberMemory();
  }
  setBytes(state, 24);  // 8 read, 16 written
}

BENCHMARK(BM_CopyOwnRows)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_BlendHalfUnder)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_PlaceHalf)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
