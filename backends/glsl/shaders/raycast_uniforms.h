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

/* The counters buffer holds this many slots each of samples, terminated rays and skipped
   macro-cells, in that order. */
#define VL3_COUNTER_SLOTS 64

#endif
