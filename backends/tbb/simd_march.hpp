// AVX2+FMA sampling of 8 consecutive samples of one ray: positions, trilinear
// interpolation with gathers (x-neighbours share one 32-bit load), table indices.
#pragma once
// simd_march.cpp is compiled with -mavx2 -mfma and includes nothing of vl3's, so no
// AVX2 copy of a shared inline function can leak into the portable code.
#include <cstdint>
#include <vector>

namespace vl3 {
class Volume;
class SparseField;
}  // namespace vl3

namespace vl3::tbb_backend {

// Whether this CPU can run the AVX2 path (checked once at run time).
bool cpuHasAvx2();

// Block-local layout the SIMD path needs; `usable` is false when the block is too
// large for 32-bit offsets or has a flat axis (then the scalar path runs).
struct SimdLayout {
  bool usable = false;
  std::int32_t strideY = 0, strideZ = 0;
  std::int32_t last[3] = {0, 0, 0};  // largest base index per axis (n - 2)
  std::int64_t lastSafeOffset = 0;   // gathers whose voxel offset exceeds this would read past the end
};
SimdLayout simdLayout(const Volume& data);

// A sparse field of one level on the global lattice (an OpenVDB grid, synthetic:sparse) as
// the AVX2 brick sampler reads it; `usable` is false for AMR levels and for offsets beyond
// 32 bits (then the scalar path runs).
inline constexpr std::int32_t kConstantPage = INT32_MIN;
struct SparseSimdLayout {
  bool usable = false;
  // Per page, the offset of its brick's first voxel (brick * 9^3) less 8 (px + 9 py + 81 pz)
  // for page (px, py, pz), so that adding x + 9 y + 81 z of a global base index in the page
  // gives the voxel's offset; kConstantPage for a constant page.
  std::vector<std::int32_t> pageOffset;
  const float* pageValue = nullptr;
  const float* bricks = nullptr;
  std::int32_t pagesX = 0, pagesXY = 0;
  std::int32_t last[3] = {0, 0, 0};  // largest base index per axis (n - 2)
};
SparseSimdLayout sparseSimdLayout(const SparseField& field);

// Eight samples: the table position (index and fraction) of each, and which are finite.
struct SampleGroup {
  alignas(32) std::int32_t index[8];
  alignas(32) float fraction[8];
  unsigned finiteMask = 0xff;
  bool needsScalar = false;  // a gather would read past the data: redo this group in scalar code
};

// Front-to-back state of one ray: premultiplied colour, transmittance, samples taken.
struct RayState {
  alignas(16) float colour[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  float transmittance = 1.0f;
  std::int64_t taken = 0;
};

struct TableView {
  const float* entries = nullptr;  // premultiplied RGBA, one padding entry at the end
  float lo = 0.0f, scale = 0.0f, last = 0.0f;
};

enum class RunEnd { Done, Opaque, NeedsScalar };

// Samples and composites j = first .. last of the ray p(j) = start + j * delta until the
// transmittance falls to minTransmittance. On NeedsScalar, `first` is the group (of up to
// 8 samples) the caller must do in scalar code before calling again.
template <class T>
RunEnd marchRun(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                std::int64_t& first, std::int64_t last, const TableView& table, float minTransmittance,
                RayState& state);

// marchRun over a sparse field's bricks (global index coordinates); never NeedsScalar.
RunEnd marchSparseRun(const SparseSimdLayout& layout, const float start[3], const float delta[3], std::int64_t& first,
                      std::int64_t last, const TableView& table, float minTransmittance, RayState& state);

// Samples j0 .. j0 + 7 of the ray p(j) = start + j * delta (block-local coordinates).
template <class T>
void sampleGroup(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3], float j0,
                 float tableLo, float tableScale, float tableLast, SampleGroup& out);

}  // namespace vl3::tbb_backend
