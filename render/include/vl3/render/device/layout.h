/* The layouts host code and device kernels share, defined once: this text compiles as C++, as
   OpenCL C (prepended to raycast.cl) and as GLSL 4.5 (std430 storage blocks). */
#ifndef VL3_RENDER_DEVICE_LAYOUT_H
#define VL3_RENDER_DEVICE_LAYOUT_H

/* Limits of the kernels, and their refusals: a scene beyond them fails naming them. */
#define VL3_MAX_LEVELS 8 /* sparse and AMR levels */
#define VL3_MAX_PLANES 8 /* clip planes */
#define VL3_MAX_LIGHTS 8
/* Edge of a macro-cell in voxels (render's kMacroCellSize); a sparse page has as many cells,
   and its brick (VL3_BRICK_SIDE)^3 points. */
#define VL3_CELL_SIZE 8
#define VL3_BRICK_SIDE 9
/* The counters buffer holds this many slots each of samples, early-terminated rays, skipped
   macro-cells and skipped tiles, in that order. */
#define VL3_COUNTER_SLOTS 64
#define VL3_COUNTER_KINDS 4

/* GL binding points: texture units, then shader storage buffers. */
#define VL3_UNIT_VOLUME 0
#define VL3_UNIT_TABLE 1
#define VL3_UNIT_EMPTY_CELLS 2
#define VL3_UNIT_GRADIENTS 3
#define VL3_BUFFER_FRAME 0
#define VL3_BUFFER_COUNTERS 1
#define VL3_BUFFER_BRICKS 2
#define VL3_BUFFER_PAGE_BRICK 3
#define VL3_BUFFER_PAGE_VALUE 4
#define VL3_BUFFER_LEVELS 5
#define VL3_BUFFER_EFFECTS 6
#define VL3_BUFFER_PRE_TABLE 7

/* Each layout is a list of fields, so that the declarations below and the tests that check
   every field's offset on each compiler come from the same text: S(type, name) a scalar,
   A(type, name, n) an array, A2(type, name, n, m) an array of arrays. Only 4-byte scalars, and
   doubles before them, so C, OpenCL C and std430 agree without padding. */

/* The camera, the global sample lattice and one brick's owned box, in the precision the rays
   are set up in: halfWidth and halfHeight are tan(fov/2) terms or ortho half extents; dt the
   world distance between samples, tNear the near clip; boxLo/boxHi the brick's owned box and
   dataLo its first stored voxel, in global index space. */
#define VL3_RAY_SETUP_FIELDS(S, A, Real)                                                       \
  A(Real, eye, 3) A(Real, forward, 3) A(Real, right, 3) A(Real, up, 3) S(Real, halfWidth)     \
  S(Real, halfHeight) A(Real, gridOrigin, 3) A(Real, spacing, 3) S(Real, dt) S(Real, tNear)  \
  A(Real, boxLo, 3) A(Real, boxHi, 3) A(Real, dataLo, 3)

/* Everything else one brick's draw needs: perspective 1 or orthographic 0; closedHi whether
   the owned box includes its upper face per axis; dims the brick's stored voxels; the sample
   table read at (v - tableLo) * tableScale clamped to [0, tableLast]; early termination at or
   below minTransmittance; texel value to data value by valueScale and valueOffset; cellGrid
   the brick's macro-cells. */
#define VL3_FRAME_FIELDS(S, A)                                                                 \
  S(int, width) S(int, height) S(int, perspective) A(int, closedHi, 3) A(int, dims, 3)         \
  S(float, tableLo) S(float, tableScale) S(float, tableLast) S(float, minTransmittance)        \
  S(float, valueScale) S(float, valueOffset) A(int, cellGrid, 3)

/* Sparse and AMR fields: per level, placed against the global lattice (q = p * scale + offset),
   its point dims, its page grid and its first entry in the page tables. */
#define VL3_LEVELS_FIELDS(S, A, A2)                                                            \
  S(int, count) A2(int, dims, VL3_MAX_LEVELS, 3) A2(int, pages, VL3_MAX_LEVELS, 3)             \
  A(int, firstPage, VL3_MAX_LEVELS) A2(float, scale, VL3_MAX_LEVELS, 3)                        \
  A2(float, offset, VL3_MAX_LEVELS, 3)

/* The scene's effects, in the volume's global index space: planes clip where dot(xyz, p) > w;
   lights are a unit world direction toward the light (0: headlight) and an intensity; spacing
   world units per voxel; last the largest index position per axis (dims - 1); the
   pre-integrated table read at (v - preLo) * preScale in [0, preSize - 1]; gradientScale the
   precomputed gradients' index-space gradient per integer step (GradientVolume::scale);
   wholeShininess the shininess where it is a whole number up to 1024, else -1. */
#define VL3_EFFECTS_FIELDS(S, A, A2)                                                           \
  A2(float, planes, VL3_MAX_PLANES, 4) A2(float, lights, VL3_MAX_LIGHTS, 4) A(float, spacing, 3) \
  A(float, last, 3) S(float, ambient) S(float, diffuse) S(float, specular) S(float, shininess)  \
  S(float, gradientThreshold) S(float, iso) A(float, isoColour, 3) S(float, preLo)             \
  S(float, preScale) S(int, preSize) S(int, planeCount) S(int, lightCount) S(int, jitterSeed)   \
  S(float, gradientScale) S(int, wholeShininess)

#define VL3_DECLARE_SCALAR(type, name) type name;
#define VL3_DECLARE_ARRAY(type, name, n) type name[n];
#define VL3_DECLARE_ARRAY2(type, name, n, m) type name[n][m];

#if defined(VL3_GLSL)
/* The GLSL ray caster reads one frame per draw: ray setup in double, then the frame. The shader
   copies it into a variable of its own once per fragment (reads from a storage block in the
   sample loop cost llvmpipe a tenth of the frame time). */
struct Vl3GlFrame {
  VL3_RAY_SETUP_FIELDS(VL3_DECLARE_SCALAR, VL3_DECLARE_ARRAY, double)
  VL3_FRAME_FIELDS(VL3_DECLARE_SCALAR, VL3_DECLARE_ARRAY)
};
layout(std430, binding = VL3_BUFFER_FRAME) readonly buffer Vl3FrameBlock {
  Vl3GlFrame stored;
} frameBlock;
layout(std430, binding = VL3_BUFFER_LEVELS) readonly buffer Vl3LevelsBlock {
  VL3_LEVELS_FIELDS(VL3_DECLARE_SCALAR, VL3_DECLARE_ARRAY, VL3_DECLARE_ARRAY2)
} levels;
layout(std430, binding = VL3_BUFFER_EFFECTS) readonly buffer Vl3EffectsBlock {
  VL3_EFFECTS_FIELDS(VL3_DECLARE_SCALAR, VL3_DECLARE_ARRAY, VL3_DECLARE_ARRAY2)
} fx;
#elif defined(__OPENCL_VERSION__)
/* The kernel declares its Vl3RaySetup from VL3_RAY_SETUP_FIELDS in its own precision. */
typedef struct {
  VL3_FRAME_FIELDS(VL3_DECLARE_SCALAR, VL3_DECLARE_ARRAY)
} Vl3Frame;
typedef struct {
  VL3_LEVELS_FIELDS(VL3_DECLARE_SCALAR, VL3_DECLARE_ARRAY, VL3_DECLARE_ARRAY2)
} Vl3Levels;
typedef struct {
  VL3_EFFECTS_FIELDS(VL3_DECLARE_SCALAR, VL3_DECLARE_ARRAY, VL3_DECLARE_ARRAY2)
} Vl3Effects;
#else
namespace vl3::device {
template <class Real>
struct Vl3RaySetup {
  VL3_RAY_SETUP_FIELDS(VL3_DECLARE_SCALAR, VL3_DECLARE_ARRAY, Real)
};
struct Vl3Frame {
  VL3_FRAME_FIELDS(VL3_DECLARE_SCALAR, VL3_DECLARE_ARRAY)
};
/* GLSL's Vl3FrameBlock. */
struct Vl3GlFrame {
  VL3_RAY_SETUP_FIELDS(VL3_DECLARE_SCALAR, VL3_DECLARE_ARRAY, double)
  VL3_FRAME_FIELDS(VL3_DECLARE_SCALAR, VL3_DECLARE_ARRAY)
};
struct Vl3Levels {
  VL3_LEVELS_FIELDS(VL3_DECLARE_SCALAR, VL3_DECLARE_ARRAY, VL3_DECLARE_ARRAY2)
};
struct Vl3Effects {
  VL3_EFFECTS_FIELDS(VL3_DECLARE_SCALAR, VL3_DECLARE_ARRAY, VL3_DECLARE_ARRAY2)
};
}  // namespace vl3::device
#endif

#endif
