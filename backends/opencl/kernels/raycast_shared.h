/* Structs the OpenCL host code and the ray-casting kernel share, defined once:
   the host includes this header, and prepends its text to the kernel source. */
#ifndef VL3_RAYCAST_SHARED_H
#define VL3_RAYCAST_SHARED_H

#ifdef __OPENCL_VERSION__
typedef int vl3_int;
typedef float vl3_float;
#else
#include <CL/cl_platform.h>
typedef cl_int vl3_int;
typedef cl_float vl3_float;
#endif

/* The camera, the global sample lattice and one brick's owned box, in the precision
   the rays are set up in (double where the device has cl_khr_fp64, else float).
   A macro, so the host can instantiate it for both and the kernel for its own. */
#define VL3_DEFINE_RAY_SETUP(Name, Real)                                                   \
  typedef struct {                                                                         \
    Real eye[3], forward[3], right[3], up[3];                                              \
    Real halfWidth, halfHeight;     /* tan(fov/2) * aspect terms, or ortho half extents */ \
    Real gridOrigin[3], spacing[3]; /* world placement of the whole volume */              \
    Real dt, tNear;                 /* world distance between samples; near clip */        \
    Real boxLo[3], boxHi[3];        /* the brick's owned box, global index space */        \
    Real dataLo[3];                 /* global index of the brick's first stored voxel */   \
  } Name;

/* Everything else a frame needs, all 4-byte fields so host and device agree on layout. */
typedef struct {
  vl3_int width, height;
  vl3_int perspective;                      /* 1: perspective, 0: orthographic */
  vl3_int closedHi[3];                      /* owned box includes its upper face on this axis */
  vl3_int dims[3];                          /* stored voxels of the brick */
  vl3_float tableLo, tableScale, tableLast; /* sample table: (v - lo) * scale in [0, last] */
  vl3_float minTransmittance;               /* early termination below this */
  vl3_float valueScale, valueOffset;        /* filtered path: texel value -> data value */
  vl3_int cellGrid[3];                      /* macro-cells of the brick (empty-space skipping) */
} Vl3Frame;

/* Sparse and AMR fields (VL3_SPARSE): up to this many levels, each placed against the global
   lattice (q = p * scale + offset) with its page grid and first entry in the page tables. */
#define VL3_MAX_LEVELS 8
typedef struct {
  vl3_int count;
  vl3_int dims[VL3_MAX_LEVELS][3];
  vl3_int pages[VL3_MAX_LEVELS][3];
  vl3_int firstPage[VL3_MAX_LEVELS];
  vl3_float scale[VL3_MAX_LEVELS][3];
  vl3_float offset[VL3_MAX_LEVELS][3];
} Vl3Levels;

/* The scene's effects (VL3_EFFECTS variants), in the volume's global index space; the kernel
   moves planes and bounds into its own sample coordinates per brick. */
#define VL3_MAX_PLANES 8
#define VL3_MAX_LIGHTS 8
typedef struct {
  vl3_float planes[VL3_MAX_PLANES][4]; /* clipped where dot(xyz, p) > w */
  vl3_float lights[VL3_MAX_LIGHTS][4]; /* unit world direction toward the light (0: headlight), intensity */
  vl3_float spacing[3];                /* world units per voxel */
  vl3_float last[3];                   /* largest index position per axis (dims - 1) */
  vl3_float ambient, diffuse, specular, shininess, gradientThreshold;
  vl3_float iso, isoColour[3];
  vl3_float preLo, preScale; /* pre-integrated table: (v - lo) * scale in [0, size - 1] */
  vl3_int preSize, planeCount, lightCount, jitterSeed;
} Vl3Effects;

/* Edge of a macro-cell in voxels (core's kMacroCellSize); a sparse page has as many cells,
   and its brick (VL3_BRICK_SIDE)^3 points. */
#define VL3_BRICK_SIDE 9
#define VL3_CELL_SIZE 8

/* The counters buffer holds this many slots each of samples, early-terminated rays and
   skipped macro-cells, in that order. */
#define VL3_COUNTER_SLOTS 64

#endif
