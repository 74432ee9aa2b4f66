// SIMD sampling of 8 (AVX2+FMA) or 16 (AVX-512) consecutive samples of one ray: positions,
// trilinear interpolation with gathers (x-neighbours share one 32-bit load), table indices.
#pragma once
// simd_march.cpp (-mavx2 -mfma) and simd_march_avx512.cpp (-mavx512f/bw/vl/dq -mfma) include
// nothing of vl3's, so no AVX copy of a shared inline function can leak into portable code.
#include <cstdint>
#include <vector>

namespace vl3 {
class Volume;
class SparseField;
}  // namespace vl3

namespace vl3::tbb_backend {

// The paths of the march, widest first. VL3_TBB_ISA=avx512|avx2|scalar picks one; unset, the
// widest this CPU runs. AVX-512 needs F, BW, VL and DQ; AVX2 needs FMA too.
enum class SimdIsa { Avx512, Avx2, Scalar };
bool cpuHasAvx2();
// Whether this CPU runs `isa` (scalar: always).
bool cpuRuns(SimdIsa isa);
// VL3_TBB_ISA's path, or the widest this CPU has; throws vl3::Error naming VL3_TBB_ISA for an
// unknown value or a path this CPU cannot run.
SimdIsa chosenSimdIsa();
const char* simdIsaName(SimdIsa isa);

// Block-local layout the SIMD paths need; `usable` is false when the block is too
// large for 32-bit offsets or has a flat axis (then the scalar path runs).
struct SimdLayout {
  bool usable = false;
  std::int32_t strideY = 0, strideZ = 0;
  std::int32_t last[3] = {0, 0, 0};  // largest base index per axis (n - 2)
  std::int64_t lastSafeOffset = 0;   // gathers whose voxel offset exceeds this would read past the end
};
SimdLayout simdLayout(const Volume& data);

// A sparse field of one level on the global lattice (an OpenVDB grid, synthetic:sparse) as
// the AVX2 brick sampler reads it (on the AVX-512 path too); `usable` is false for AMR levels
// and for offsets beyond 32 bits (then the scalar path runs).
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

// A group of samples: the table position (index and fraction) of each, and which are finite;
// shaded groups also carry each sample's lighting, lit = min(rgb * lightScale + alpha * lightAdd, alpha).
template <int Lanes>
struct SampleGroupOf {
  alignas(64) std::int32_t index[Lanes];
  alignas(64) float fraction[Lanes];
  alignas(64) float lightScale[Lanes];
  alignas(64) float lightAdd[Lanes];
  // Pre-integrated groups: `index` is the entry of each sample's front segment (front, value) and
  // `fraction` the value's; the back segment's (value, back) entry and the front's and back's fractions.
  alignas(64) std::int32_t backIndex[Lanes];
  alignas(64) float frontFraction[Lanes];
  alignas(64) float backFraction[Lanes];
  unsigned finiteMask = (1u << Lanes) - 1;
  bool needsScalar = false;  // a gather would read past the data: redo this group in scalar code
};
using SampleGroup = SampleGroupOf<8>;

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

// The voxel types the SIMD paths gather, for their explicit instantiations: X(T) for each.
#define VL3_SIMD_VOXEL_TYPES(X) X(std::uint8_t) X(std::int8_t) X(std::uint16_t) X(std::int16_t) X(float)

// marchRun on the AVX-512 path, 16 samples a group (simd_march_avx512.cpp): the same samples,
// interpolated and composited with the same operations in the same order, so the image is
// bit for bit the AVX2 path's. On NeedsScalar, the group of up to 16 samples at `first`.
template <class T>
RunEnd marchRun16(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                  std::int64_t& first, std::int64_t last, const TableView& table, float minTransmittance,
                  RayState& state);

// Effects inside the AVX2 march (emission-absorption with shading, clip planes, pre-integration
// or any of them together): the gradient by the scene's rule from the group's own gathers and the
// lighting in lanes, and the clip test per lane. The rules are gradients.hpp's and effects.hpp's
// (shadePremultiplied, isClipped), the lighting in other rounding.
enum class SimdGradient { Central, Precomputed, Trilinear };
inline constexpr int kSimdLights = 8, kSimdPlanes = 8;
// A pre-integrated table as the march reads it (effects.hpp's PreIntegratedTable): size x size
// premultiplied RGBA, entry (front, back) at front * size + back.
struct PreIntegratedView {
  const float* entries = nullptr;  // floatEntries; null: the scene has no pre-integration
  int size = 0;
  float lo = 0.0f, scale = 0.0f;
};
struct MarchEffects {
  bool shade = false;
  SimdGradient gradient = SimdGradient::Trilinear;
  const std::int16_t* gradients = nullptr;  // precomputed: the block's x, y, z, 0 a voxel
  float gradientScale = 0.0f;
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // the volume's index bounds, block-local (central's taps)
  float inverseSpacing[3] = {1, 1, 1};
  float ambient = 0, diffuse = 0, specular = 0, threshold = 0, shininess = 0;
  int wholeShininess = -1;  // the shininess when it is a whole number up to 1024 (powers by squaring)
  int lightCount = 0;
  // Per ray: the unit direction toward each light, the halfway vector to the eye, the intensity.
  float toLight[kSimdLights][3], halfway[kSimdLights][3], intensity[kSimdLights];
  // A block-local sample p is clipped where dot(plane.xyz, p) > plane.w.
  int planeCount = 0;
  float planes[kSimdPlanes][4];
  PreIntegratedView preIntegrated;
};

// marchRun with the effects; clipped samples are neither taken nor composited. On NeedsScalar
// (a gather, a central tap included, would overrun) the group of up to 8 samples at `first` is
// the caller's to do in scalar code.
template <class T>
RunEnd marchEffectsRun(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                       std::int64_t& first, std::int64_t last, const TableView& table, const MarchEffects& effects,
                       float minTransmittance, RayState& state);

// Pre-integrated emission-absorption in the AVX2 march (effects.hpp's preIntegratedSample, in other
// rounding): each sample's segments run to the midpoints with the samples before and after it,
// which are sampled where the scalar path samples them (clamped into the volume, effects.lo/hi)
// and shared by neighbouring lanes and groups; clip planes and shading as in marchEffectsRun.
// On NeedsScalar the group of up to 8 samples at `first` is the caller's.
template <class T>
RunEnd marchPreIntegratedRun(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                             std::int64_t& first, std::int64_t last, const MarchEffects& effects,
                             float minTransmittance, RayState& state);

// Maximum-intensity projection in the AVX2 march: the largest finite value of the samples
// first .. last that `effects`' clip planes leave into `highest` (non-finite samples are left
// out, as the scalar path does), and the samples the planes leave counted into `taken`. On
// NeedsScalar, the group of up to 8 samples at `first` is the caller's to do in scalar code.
template <class T>
RunEnd marchMaximumRun(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                       std::int64_t& first, std::int64_t last, const MarchEffects& effects, float& highest,
                       std::int64_t& taken);

// Isosurfaces in the AVX2 march: the first pair of consecutive finite samples of first .. last
// that crosses `iso` (effects.hpp's crossesIso), `before` being the sample before `first`; a
// sample `effects`' clip planes cut counts as non-finite, and the others up to the hit are
// counted into `taken`. Opaque: `hit` is the later sample of the pair; Done: none, and `before`
// is the run's last sample; on NeedsScalar the group of up to 8 samples at `first` is the
// caller's (`before` still holds).
template <class T>
RunEnd marchIsoRun(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                   std::int64_t& first, std::int64_t last, const MarchEffects& effects, float iso, float& before,
                   std::int64_t& hit, std::int64_t& taken);

// marchEffectsRun on the AVX-512 path, 16 samples a group (simd_march_avx512.cpp): each lane the
// AVX2 march's operations, so the image is the AVX2 path's bit for bit. On NeedsScalar, the group
// of up to 16 samples at `first` is the caller's, to take as the AVX2 path does.
template <class T>
RunEnd marchEffectsRun16(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                         std::int64_t& first, std::int64_t last, const TableView& table, const MarchEffects& effects,
                         float minTransmittance, RayState& state);

// marchMaximumRun and marchIsoRun on the AVX-512 path, 16 samples a group (simd_march_avx512.cpp):
// the same values, maximum, crossing and count. On NeedsScalar, the group of up to 16 samples
// at `first` is the caller's, to take as the AVX2 path does.
template <class T>
RunEnd marchMaximumRun16(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                         std::int64_t& first, std::int64_t last, const MarchEffects& effects, float& highest,
                         std::int64_t& taken);
template <class T>
RunEnd marchIsoRun16(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3],
                     std::int64_t& first, std::int64_t last, const MarchEffects& effects, float iso, float& before,
                     std::int64_t& hit, std::int64_t& taken);

// marchRun over a sparse field's bricks (global index coordinates); never NeedsScalar.
RunEnd marchSparseRun(const SparseSimdLayout& layout, const float start[3], const float delta[3], std::int64_t& first,
                      std::int64_t last, const TableView& table, float minTransmittance, RayState& state);

// Samples j0 .. j0 + 7 of the ray p(j) = start + j * delta (block-local coordinates).
template <class T>
void sampleGroup(const T* voxels, const SimdLayout& layout, const float start[3], const float delta[3], float j0,
                 float tableLo, float tableScale, float tableLast, SampleGroup& out);

}  // namespace vl3::tbb_backend
