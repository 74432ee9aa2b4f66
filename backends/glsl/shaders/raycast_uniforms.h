/* The uniform block the GLSL ray caster reads, defined once for C++ and GLSL: the same
   text is a C++ struct and an std140 block (doubles first, then 4-byte scalars). */
#ifndef VL3_RAYCAST_UNIFORMS_H
#define VL3_RAYCAST_UNIFORMS_H

#ifdef VL3_GLSL
#define VL3_BLOCK(name) layout(std140, binding = 0) uniform name
#else
#define VL3_BLOCK(name) struct name
#endif

/* Camera, lattice and the brick's owned box in double; per-frame scalars after. */
VL3_BLOCK(Vl3Frame) {
  double eyeX, eyeY, eyeZ;
  double forwardX, forwardY, forwardZ;
  double rightX, rightY, rightZ;
  double upX, upY, upZ;
  double halfWidth, halfHeight;         /* tan(fov/2) * aspect terms, or ortho half extents */
  double originX, originY, originZ;     /* world placement of the whole volume */
  double spacingX, spacingY, spacingZ;
  double dt, tNear;                     /* world distance between samples; near clip */
  double boxLoX, boxLoY, boxLoZ;        /* the brick's owned box, global index space */
  double boxHiX, boxHiY, boxHiZ;
  double dataLoX, dataLoY, dataLoZ;     /* global index of the brick's first stored voxel */
  int width, height, perspective;
  int closedHiX, closedHiY, closedHiZ;  /* owned box includes its upper face on this axis */
  int dimX, dimY, dimZ;                 /* stored voxels of the brick */
  float tableLo, tableScale, tableLast; /* sample table: (v - lo) * scale in [0, last] */
  float minTransmittance;               /* a ray stops at or below this */
  float valueScale, valueOffset;        /* texel value -> data value */
  int cellGridX, cellGridY, cellGridZ;  /* macro-cells of the brick (empty-space skipping) */
};

/* The scene's effects (VL3_EFFECTS variants) in a std430 storage block, global index space;
   4-byte scalars and arrays of them only, so the C++ struct has the same layout. */
#ifdef VL3_GLSL
#define VL3_EFFECTS_BLOCK(name) layout(std430, binding = 6) readonly buffer name
#else
#define VL3_EFFECTS_BLOCK(name) struct name
#endif
#define VL3_MAX_PLANES 8
#define VL3_MAX_LIGHTS 8
VL3_EFFECTS_BLOCK(Vl3Effects) {
  float fxPlanes[4 * VL3_MAX_PLANES]; /* normal, offset: clipped where dot(normal, p) > offset */
  float fxLights[4 * VL3_MAX_LIGHTS]; /* unit world direction toward the light (0: headlight), intensity */
  float fxSpacing[3];                 /* world units per voxel */
  float fxLast[3];                    /* largest index position per axis (dims - 1) */
  float fxAmbient, fxDiffuse, fxSpecular, fxShininess, fxGradientThreshold;
  float fxIso;
  float fxIsoColour[3];
  float fxPreLo, fxPreScale; /* pre-integrated table: (v - lo) * scale in [0, size - 1] */
  int fxPreSize, fxPlaneCount, fxLightCount, fxJitterSeed;
};

/* The counters buffer holds this many slots each of samples, terminated rays and skipped
   macro-cells, in that order. */
#define VL3_COUNTER_SLOTS 64

#endif
