/* Ray casting of one brick, one work-item per pixel. The host prepends render's
   device/layout.h (the structs and limits it shares with the host) and builds one
   variant per feature set with -D options (cached per device):
   VL3_FP64 (rays set up in double), VL3_VOXEL (stored type), VL3_VOXEL_IS_FLOAT,
   VL3_FILTERED (image sampling instead of exact trilinear), VL3_ACCUMULATE (continue
   the pixel's earlier bricks), VL3_INDEX (int or long offsets),
   VL3_LANES (8: samples in vectors of eight, for CPUs; 1: one at a time, for GPUs),
   VL3_SKIP_EMPTY (walk macro-cells and jump over those the transfer function hides),
   VL3_NEAREST (the nearest lattice point's value instead of trilinear blending),
   VL3_SPARSE (a sparse or AMR field: bricks through page tables, on the field's lattice),
   VL3_EFFECTS (the scene asks for effects; then VL3_MODE 0 emission-absorption, 1 MIP,
   2 isosurface, and VL3_SHADE, VL3_CLIP, VL3_JITTER, VL3_PREINT each on or off, and
   VL3_GRADIENT: 0 central differences, 1 the precomputed gradients, 2 the trilinear cell's). */

/* Ray setup follows core's double arithmetic operation by operation (RayGenerator,
   toLattice, ownedSpan); contraction into fma would change which samples a block owns. */
#pragma OPENCL FP_CONTRACT OFF

#if VL3_FP64
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double real;
#else
typedef float real;
#endif

typedef struct {
  VL3_RAY_SETUP_FIELDS(VL3_DECLARE_SCALAR, VL3_DECLARE_ARRAY, real)
} Vl3RaySetup;

typedef struct {
  real origin[3];     /* index-space position at t = 0 */
  real direction[3];  /* index-space displacement per world unit */
} LatticeRay;

static LatticeRay latticeRay(const Vl3RaySetup* s, int px, int py, const Vl3Frame* frame) {
  const real sx = ((real)2.0 * ((real)px + (real)0.5) / (real)frame->width - (real)1.0) * s->halfWidth;
  const real sy = ((real)1.0 - (real)2.0 * ((real)py + (real)0.5) / (real)frame->height) * s->halfHeight;
  real origin[3], direction[3];
  if (frame->perspective) {
    for (int a = 0; a < 3; ++a) {
      const real across = s->forward[a] + sx * s->right[a];
      direction[a] = across + sy * s->up[a];
      origin[a] = s->eye[a];
    }
    const real squared = direction[0] * direction[0] + direction[1] * direction[1] + direction[2] * direction[2];
    const real inverse = (real)1.0 / sqrt(squared);
    for (int a = 0; a < 3; ++a) direction[a] = direction[a] * inverse;
  } else {
    for (int a = 0; a < 3; ++a) {
      const real across = s->eye[a] + sx * s->right[a];
      origin[a] = across + sy * s->up[a];
      direction[a] = s->forward[a];
    }
  }
  LatticeRay ray;
  for (int a = 0; a < 3; ++a) {
    ray.origin[a] = (origin[a] - s->gridOrigin[a]) / s->spacing[a];
    ray.direction[a] = direction[a] / s->spacing[a];
  }
  return ray;
}

static bool owned(const LatticeRay* ray, const Vl3RaySetup* s, const Vl3Frame* frame, long k) {
  const real t = (real)k * s->dt;
  if (!(t >= s->tNear)) return false;
  for (int a = 0; a < 3; ++a) {
    const real p = ray->origin[a] + t * ray->direction[a];
    if (!(p >= s->boxLo[a])) return false;
    if (frame->closedHi[a] ? !(p <= s->boxHi[a]) : !(p < s->boxHi[a])) return false;
  }
  return true;
}

/* The ray's interval in the box widened by far more than rounding: it may only add
   candidates, which owned() then removes. Returns false when the ray misses the box. */
static bool candidateInterval(const LatticeRay* ray, const Vl3RaySetup* s, real* t0, real* t1) {
  const real margin = (real)1e-6;
  *t0 = -INFINITY;
  *t1 = INFINITY;
  for (int a = 0; a < 3; ++a) {
    const real lo = s->boxLo[a] - margin, hi = s->boxHi[a] + margin;
    if (ray->direction[a] == (real)0.0) {
      if (ray->origin[a] < lo || ray->origin[a] > hi) return false;
      continue;
    }
    real ta = (lo - ray->origin[a]) / ray->direction[a];
    real tb = (hi - ray->origin[a]) / ray->direction[a];
    if (ta > tb) {
      const real swap = ta;
      ta = tb;
      tb = swap;
    }
    *t0 = fmax(*t0, ta);
    *t1 = fmin(*t1, tb);
  }
  *t0 = fmax(*t0, s->tNear);
  return *t0 <= *t1;
}

/* Binary search between a sample known owned and one known not (either side of it):
   the owned sample next to the boundary. */
static long ownedEdge(const LatticeRay* ray, const Vl3RaySetup* s, const Vl3Frame* frame, long inside, long outside) {
  while (inside - outside > 1 || outside - inside > 1) {
    const long m = inside + (outside - inside) / 2;
    if (owned(ray, s, frame, m))
      inside = m;
    else
      outside = m;
  }
  return inside;
}

/* First and last owned sample index (last < first: none), as core's ownedSpan. */
static long2 ownedSpan(const LatticeRay* ray, const Vl3RaySetup* s, const Vl3Frame* frame) {
  const long2 none = (long2)(0, -1);
  real t0, t1;
  if (!candidateInterval(ray, s, &t0, &t1)) return none;
  const long kLo = (long)floor(t0 / s->dt) - 2;
  const long kHi = (long)ceil(t1 / s->dt) + 2;
  /* Owned samples are contiguous in k: find one, then search both ends. */
  long inside = kLo + (kHi - kLo) / 2;
  if (!owned(ray, s, frame, inside)) {
    inside = -1;
    for (long k = kLo; k <= kHi && inside < 0; ++k)
      if (owned(ray, s, frame, k)) inside = k;
  }
  if (inside < 0) return none;
  return (long2)(ownedEdge(ray, s, frame, inside, kLo), ownedEdge(ray, s, frame, inside, kHi));
}

/* Per-ray sampling constants for one brick: the clamp limits, strides and corner
   offsets of trilinear interpolation (a flat axis interpolates nothing). */
typedef struct {
  int last[3];
  int strideY, strideZ;
  int dx, dy, dz;
  float valueScale, valueOffset;
#if VL3_SPARSE
  __global const int* pageBrick;
  __global const float* pageValue;
  const Vl3Levels* levels;
#endif
} Sampler;

static Sampler makeSampler(const Vl3Frame* frame) {
  Sampler s;
  for (int a = 0; a < 3; ++a) s.last[a] = max(frame->dims[a] - 2, 0);
  s.strideY = frame->dims[0];
  s.strideZ = frame->dims[0] * frame->dims[1]; /* only read when VL3_INDEX is int */
  s.dx = frame->dims[0] > 1 ? 1 : 0;
  s.dy = frame->dims[1] > 1 ? s.strideY : 0;
  s.dz = frame->dims[2] > 1 ? s.strideZ : 0;
  s.valueScale = frame->valueScale;
  s.valueOffset = frame->valueOffset;
  return s;
}

#if VL3_SPARSE
#define VolumeData __global const float*

/* One level's trilinear value at position p of the field's lattice (core's SparseField::sampleLevel). */
static float sampleLevel(const Sampler* s, VolumeData bricks, int l, float3 p) {
  const Vl3Levels* L = s->levels;
  const float position[3] = {p.x, p.y, p.z};
  int within[3], page[3];
  float f[3];
  for (int a = 0; a < 3; ++a) {
    const float q = clamp(position[a] * L->scale[l][a] + L->offset[l][a], 0.0f, (float)(L->dims[l][a] - 1));
    const int i = min((int)q, L->dims[l][a] - 2);
    f[a] = q - (float)i;
    page[a] = i / VL3_CELL_SIZE;
    within[a] = i - page[a] * VL3_CELL_SIZE;
  }
  const int index = L->firstPage[l] + page[0] + L->pages[l][0] * (page[1] + L->pages[l][1] * page[2]);
  const int brick = s->pageBrick[index];
  if (brick < 0) return s->pageValue[index];
  const int dy = VL3_BRICK_SIDE, dz = VL3_BRICK_SIDE * VL3_BRICK_SIDE;
  VolumeData v = bricks + (size_t)brick * (size_t)(dz * VL3_BRICK_SIDE) + (within[0] + dy * within[1] + dz * within[2]);
  const float c00 = mix(v[0], v[1], f[0]), c10 = mix(v[dy], v[dy + 1], f[0]);
  const float c01 = mix(v[dz], v[dz + 1], f[0]), c11 = mix(v[dz + dy], v[dz + dy + 1], f[0]);
  return mix(mix(c00, c10, f[1]), mix(c01, c11, f[1]), f[2]);
}

/* The finest level with data at p (a NaN corner falls back to the next coarser one). */
static float sampleVolume(const Sampler* s, VolumeData bricks, const Vl3Frame* frame, float3 p) {
#if VL3_NEAREST
  p = floor(p + (float3)(0.5f)); /* the interpolant at the nearest lattice point */
#endif
  for (int l = s->levels->count - 1; l >= 0; --l) {
    const float v = sampleLevel(s, bricks, l, p);
    if (!isnan(v)) return v;
  }
  return NAN;
}
#elif VL3_FILTERED
#define VolumeData __read_only image3d_t

__constant sampler_t linearSampler = CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE | CLK_FILTER_LINEAR;

/* The device's filtered sampling; texel centres sit at i + 0.5. */
static float sampleVolume(const Sampler* s, VolumeData volume, const Vl3Frame* frame, float3 p) {
  const float texel = read_imagef(volume, linearSampler, (float4)(p.x + 0.5f, p.y + 0.5f, p.z + 0.5f, 0.0f)).x;
  return texel * s->valueScale + s->valueOffset;
}
#else
#define VolumeData __global const VL3_VOXEL*

/* Exact trilinear interpolation in brick-local voxel coordinates, as the CPU backends. */
static float sampleVolume(const Sampler* s, VolumeData volume, const Vl3Frame* frame, float3 p) {
#if VL3_NEAREST
  p = floor(p + (float3)(0.5f)); /* the interpolant at the nearest lattice point is that voxel */
#endif
  const int ix = clamp((int)p.x, 0, s->last[0]);
  const int iy = clamp((int)p.y, 0, s->last[1]);
  const int iz = clamp((int)p.z, 0, s->last[2]);
  const float fx = s->dx ? p.x - (float)ix : 0.0f;
  const float fy = s->dy ? p.y - (float)iy : 0.0f;
  const float fz = s->dz ? p.z - (float)iz : 0.0f;
  const VL3_INDEX strideY = (VL3_INDEX)frame->dims[0], strideZ = strideY * (VL3_INDEX)frame->dims[1];
  const VL3_INDEX dx = s->dx, dy = s->dy ? strideY : 0, dz = s->dz ? strideZ : 0;
  VolumeData v = volume + ((VL3_INDEX)ix + strideY * (VL3_INDEX)iy + strideZ * (VL3_INDEX)iz);
  const float v000 = (float)v[0], v100 = (float)v[dx], v010 = (float)v[dy], v110 = (float)v[dy + dx];
  const float v001 = (float)v[dz], v101 = (float)v[dz + dx], v011 = (float)v[dz + dy], v111 = (float)v[dz + dy + dx];
  /* mix(a, b, f) = a + (b - a) f, along x, then y, then z (the CPU backends' order). */
  return mix(mix(mix(v000, v100, fx), mix(v010, v110, fx), fy), mix(mix(v001, v101, fx), mix(v011, v111, fx), fy), fz);
}
#endif

#if VL3_LANES == 8
/* CPU devices: eight consecutive samples of a ray at once in vector registers (the
   drivers do not vectorise across work-items around a data-dependent loop). */
#if VL3_FILTERED || VL3_SPARSE
static float8 sampleVolume8(const Sampler* s, VolumeData volume, const Vl3Frame* frame, float8 x, float8 y,
                            float8 z) {
  float xs[8], ys[8], zs[8], values[8];
  vstore8(x, 0, xs);
  vstore8(y, 0, ys);
  vstore8(z, 0, zs);
  for (int k = 0; k < 8; ++k) values[k] = sampleVolume(s, volume, frame, (float3)(xs[k], ys[k], zs[k]));
  return vload8(0, values);
}
#else
static float8 gather8(VolumeData v, int8 i) {
  return (float8)((float)v[i.s0], (float)v[i.s1], (float)v[i.s2], (float)v[i.s3], (float)v[i.s4], (float)v[i.s5],
                  (float)v[i.s6], (float)v[i.s7]);
}

static float8 sampleVolume8(const Sampler* s, VolumeData volume, const Vl3Frame* frame, float8 x, float8 y,
                            float8 z) {
#if VL3_NEAREST
  x = floor(x + 0.5f);
  y = floor(y + 0.5f);
  z = floor(z + 0.5f);
#endif
  const int8 ix = clamp(convert_int8(x), 0, s->last[0]);
  const int8 iy = clamp(convert_int8(y), 0, s->last[1]);
  const int8 iz = clamp(convert_int8(z), 0, s->last[2]);
  const float8 fx = s->dx ? x - convert_float8(ix) : (float8)(0.0f);
  const float8 fy = s->dy ? y - convert_float8(iy) : (float8)(0.0f);
  const float8 fz = s->dz ? z - convert_float8(iz) : (float8)(0.0f);
  const int8 base = ix + iy * s->strideY + iz * s->strideZ;
  const float8 v000 = gather8(volume, base), v100 = gather8(volume, base + s->dx);
  const float8 v010 = gather8(volume, base + s->dy), v110 = gather8(volume, base + s->dy + s->dx);
  const float8 v001 = gather8(volume, base + s->dz), v101 = gather8(volume, base + s->dz + s->dx);
  const float8 v011 = gather8(volume, base + s->dz + s->dy), v111 = gather8(volume, base + s->dz + s->dy + s->dx);
  return mix(mix(mix(v000, v100, fx), mix(v010, v110, fx), fy), mix(mix(v001, v101, fx), mix(v011, v111, fx), fy), fz);
}
#endif
#endif

typedef struct {
  float3 colour;
  float transmittance;
  uint taken;
} RayState;

/* Composites one sample at table position x (already clamped); true once opaque enough
   (transmittance at most 1 - threshold, or exactly 0 with early termination off: then
   nothing behind can show, as in the tbb backend). Colour accumulates as C += T c,
   T *= 1 - a: the premultiplied front-to-back "over". */
static bool composite(RayState* ray, __global const float4* table, const Vl3Frame* frame, float x) {
  const int i = (int)x;
  const float f = x - (float)i;
  const float4 low = table[i], high = table[i + 1];
  const float4 c = low + f * (high - low);
  ray->colour += ray->transmittance * c.xyz;
  ray->transmittance -= ray->transmittance * c.w; /* T - T a: no bias from rounding 1 - a */
  ++ray->taken;
  return ray->transmittance <= frame->minTransmittance;
}

/* Samples j = first .. last at start + j * delta; true when the ray terminated early.
   Non-finite data values are transparent (documented policy). */
#if VL3_EFFECTS
/* What the effects of one ray need, in the brick's sample coordinates. */
typedef struct {
  __global const Vl3Effects* fx;
  __global const float4* preTable;
  float planes[VL3_MAX_PLANES][4]; /* offsets moved into sample coordinates */
  float3 lo, hi;                   /* the whole volume's index bounds */
  float3 toEye;                    /* unit world direction back along the ray */
  __global const short4* gradients; /* VL3_GRADIENT 1: the brick's, 16-bit x, y, z, 0 a voxel */
} EffectsRay;

static bool clipped(const EffectsRay* e, float3 p) {
#if VL3_CLIP
  for (int i = 0; i < e->fx->planeCount; ++i)
    if (e->planes[i][0] * p.x + e->planes[i][1] * p.y + e->planes[i][2] * p.z > e->planes[i][3]) return true;
#endif
  return false;
}

static bool inVolume(const EffectsRay* e, float3 p) {
  return p.x >= e->lo.x && p.y >= e->lo.y && p.z >= e->lo.z && p.x <= e->hi.x && p.y <= e->hi.y && p.z <= e->hi.z;
}

#if VL3_SHADE
/* The cell p's interpolant blends on the lattice [lo, hi] (gradients.hpp's latticeCell):
   its first corner, the fractions and the step to the far corner (0 on a flat axis). */
static void latticeCell(const EffectsRay* e, float3 p, float3* base, float3* fraction, float3* step) {
  const float position[3] = {p.x, p.y, p.z}, lo[3] = {e->lo.x, e->lo.y, e->lo.z}, hi[3] = {e->hi.x, e->hi.y, e->hi.z};
  float b[3], f[3], d[3];
  for (int a = 0; a < 3; ++a) {
    b[a] = lo[a];
    f[a] = 0.0f;
    d[a] = 0.0f;
    if (!(hi[a] > lo[a])) continue;
    b[a] = clamp(floor(position[a]), lo[a], hi[a] - 1.0f);
    f[a] = clamp(position[a] - b[a], 0.0f, 1.0f);
    d[a] = 1.0f;
  }
  *base = (float3)(b[0], b[1], b[2]);
  *fraction = (float3)(f[0], f[1], f[2]);
  *step = (float3)(d[0], d[1], d[2]);
}

#if VL3_GRADIENT == 1
/* The stored gradients at the cell's corners blended like the data (gradients.hpp's
   interpolatedGradient); positions are brick-local, as the gradient volume. */
static float3 gradientAt(const Sampler* s, VolumeData volume, const Vl3Frame* frame, const EffectsRay* e, float3 p) {
#if VL3_NEAREST
  p = floor(p + (float3)(0.5f)); /* nearest-point sampling reads the nearest voxel's gradient */
#endif
  float3 base, f, d;
  latticeCell(e, p, &base, &f, &d);
  const VL3_INDEX strideY = (VL3_INDEX)frame->dims[0], strideZ = strideY * (VL3_INDEX)frame->dims[1];
  const VL3_INDEX o = (VL3_INDEX)base.x + strideY * (VL3_INDEX)base.y + strideZ * (VL3_INDEX)base.z;
  const VL3_INDEX dx = (VL3_INDEX)d.x, dy = (VL3_INDEX)d.y * strideY, dz = (VL3_INDEX)d.z * strideZ;
#define VL3_CORNER(offset) convert_float3(e->gradients[o + (offset)].xyz)
  const float3 c00 = mix(VL3_CORNER(0), VL3_CORNER(dx), f.x), c10 = mix(VL3_CORNER(dy), VL3_CORNER(dy + dx), f.x);
  const float3 c01 = mix(VL3_CORNER(dz), VL3_CORNER(dz + dx), f.x);
  const float3 c11 = mix(VL3_CORNER(dz + dy), VL3_CORNER(dz + dy + dx), f.x);
#undef VL3_CORNER
  return mix(mix(c00, c10, f.y), mix(c01, c11, f.y), f.z) * e->fx->gradientScale;
}
#elif VL3_GRADIENT == 2
/* The value at a lattice point: the voxel itself (the exact path), the texel, or the sparse
   field's point. */
static float latticeValue(const Sampler* s, VolumeData volume, const Vl3Frame* frame, float3 q) {
#if VL3_SPARSE
  return sampleVolume(s, volume, frame, q);
#elif VL3_FILTERED
  const int4 texel = (int4)((int)q.x, (int)q.y, (int)q.z, 0);
  return read_imagef(volume, CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE | CLK_FILTER_NEAREST, texel).x *
             s->valueScale +
         s->valueOffset;
#else
  const VL3_INDEX strideY = (VL3_INDEX)frame->dims[0], strideZ = strideY * (VL3_INDEX)frame->dims[1];
  return (float)volume[(VL3_INDEX)q.x + strideY * (VL3_INDEX)q.y + strideZ * (VL3_INDEX)q.z];
#endif
}

/* The derivative of p's trilinear cell from its eight corners (gradients.hpp's
   trilinearGradient); zero if a corner is not finite. */
static float3 gradientAt(const Sampler* s, VolumeData volume, const Vl3Frame* frame, const EffectsRay* e, float3 p) {
  float3 base, f, d;
  latticeCell(e, p, &base, &f, &d);
  float c[2][2][2];
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 2; ++x) {
        c[z][y][x] = latticeValue(s, volume, frame, base + (float3)((float)x, (float)y, (float)z) * d);
        if (!isfinite(c[z][y][x])) return (float3)(0.0f);
      }
  const float gx = mix(mix(c[0][0][1] - c[0][0][0], c[0][1][1] - c[0][1][0], f.y),
                       mix(c[1][0][1] - c[1][0][0], c[1][1][1] - c[1][1][0], f.y), f.z);
  const float gy = mix(mix(c[0][1][0] - c[0][0][0], c[0][1][1] - c[0][0][1], f.x),
                       mix(c[1][1][0] - c[1][0][0], c[1][1][1] - c[1][0][1], f.x), f.z);
  const float gz = mix(mix(c[1][0][0] - c[0][0][0], c[1][0][1] - c[0][0][1], f.x),
                       mix(c[1][1][0] - c[0][1][0], c[1][1][1] - c[0][1][1], f.x), f.y);
  return (float3)(gx, gy, gz);
}
#else
/* Central differences one voxel either side, taps clamped into the volume (core's centralGradient). */
static float3 gradientAt(const Sampler* s, VolumeData volume, const Vl3Frame* frame, const EffectsRay* e, float3 p) {
  const float position[3] = {p.x, p.y, p.z}, lo[3] = {e->lo.x, e->lo.y, e->lo.z}, hi[3] = {e->hi.x, e->hi.y, e->hi.z};
  float g[3] = {0.0f, 0.0f, 0.0f};
  for (int a = 0; a < 3; ++a) {
    float below[3] = {position[0], position[1], position[2]}, above[3] = {position[0], position[1], position[2]};
    below[a] = clamp(position[a] - 1.0f, lo[a], hi[a]);
    above[a] = clamp(position[a] + 1.0f, lo[a], hi[a]);
    const float span = above[a] - below[a];
    if (!(span > 0.0f)) continue;
    const float difference = (sampleVolume(s, volume, frame, (float3)(above[0], above[1], above[2])) -
                              sampleVolume(s, volume, frame, (float3)(below[0], below[1], below[2]))) /
                             span;
    if (!isfinite(difference)) return (float3)(0.0f);
    g[a] = difference;
  }
  return (float3)(g[0], g[1], g[2]);
}
#endif

/* x^shininess: by squaring where the shininess is whole (a library pow keeps PoCL from
   vectorising the work-items, a third of the shaded frame's speed), else pow. */
static float specularPower(__global const Vl3Effects* fx, float x) {
  if (fx->wholeShininess < 0) return pow(x, fx->shininess);
  float result = 1.0f, base = x;
  for (int e = fx->wholeShininess; e > 0; e >>= 1) {
    if (e & 1) result *= base;
    base *= base;
  }
  return result;
}

/* A lit colour: rgb * scale (ambient and diffuse) + alpha * specular * add (the lights'
   specular sum), at most alpha. */
static float3 litColour(__global const Vl3Effects* fx, float3 rgb, float alpha, float scale, float add) {
  return fmin(rgb * scale + (float3)(alpha * fx->specular * add), (float3)(alpha));
}

/* Blinn-Phong of a premultiplied colour, lit from both sides, for an index-space gradient g
   (core's shadePremultiplied). */
static float3 shadeGradient(__global const Vl3Effects* fx, float3 toEye, float3 rgb, float alpha, float3 g) {
  const float magnitude = sqrt(dot(g, g));
  if (!(magnitude > 0.0f) || magnitude < fx->gradientThreshold) return rgb;
  const float3 w = g / (float3)(fx->spacing[0], fx->spacing[1], fx->spacing[2]);
  const float3 normal = w / sqrt(dot(w, w));
  float diffuse = 0.0f, specular = 0.0f;
  for (int i = 0; i < fx->lightCount; ++i) {
    const float3 direction = (float3)(fx->lights[i][0], fx->lights[i][1], fx->lights[i][2]);
    const float3 toLight = direction.x == 0.0f && direction.y == 0.0f && direction.z == 0.0f ? toEye : direction;
    const float3 sum = toLight + toEye;
    const float3 halfway = sum / sqrt(dot(sum, sum));
    diffuse += fx->lights[i][3] * fabs(dot(normal, toLight));
    specular += fx->lights[i][3] * specularPower(fx, fabs(dot(normal, halfway)));
  }
  return litColour(fx, rgb, alpha, fx->ambient + fx->diffuse * diffuse, specular);
}

static float3 shade(const Sampler* s, VolumeData volume, const Vl3Frame* frame, const EffectsRay* e, float3 rgb,
                    float alpha, float3 p) {
  if (!(alpha > 0.0f)) return rgb; /* a transparent sample adds nothing lit: no gradient for it */
  return shadeGradient(e->fx, e->toEye, rgb, alpha, gradientAt(s, volume, frame, e, p));
}

/* Eight samples at once (VL3_LANES 8, CPUs): shadeGradient and gradientAt lane by lane, in
   vectors, the lights aimed once a ray. */
typedef struct {
  float3 toLight[VL3_MAX_LIGHTS], halfway[VL3_MAX_LIGHTS];
} AimedLights;

/* Toward each light (a headlight: toward the eye) and halfway to the eye, as shadeGradient. */
static AimedLights aimLights(__global const Vl3Effects* fx, float3 toEye) {
  AimedLights aimed;
  for (int i = 0; i < fx->lightCount && i < VL3_MAX_LIGHTS; ++i) {
    const float3 direction = (float3)(fx->lights[i][0], fx->lights[i][1], fx->lights[i][2]);
    aimed.toLight[i] = direction.x == 0.0f && direction.y == 0.0f && direction.z == 0.0f ? toEye : direction;
    const float3 sum = aimed.toLight[i] + toEye;
    aimed.halfway[i] = sum / sqrt(dot(sum, sum));
  }
  return aimed;
}

static float8 specularPower8(__global const Vl3Effects* fx, float8 x) {
  if (fx->wholeShininess < 0) return pow(x, (float8)(fx->shininess));
  float8 result = (float8)(1.0f), base = x;
  for (int e = fx->wholeShininess; e > 0; e >>= 1) {
    if (e & 1) result *= base;
    base *= base;
  }
  return result;
}

/* shadeGradient in lanes for gradients (gx, gy, gz): lit lanes (non-zero) take
   min(rgb * scale + alpha * specular * add, alpha) (litColour), the others keep their colour. */
static int8 light8(__global const Vl3Effects* fx, const AimedLights* aimed, float8 gx, float8 gy, float8 gz,
                   float8* scale, float8* add) {
  const float8 magnitude = sqrt(gx * gx + gy * gy + gz * gz);
  const int8 lit = magnitude > 0.0f && magnitude >= fx->gradientThreshold;
  const float8 wx = gx / fx->spacing[0], wy = gy / fx->spacing[1], wz = gz / fx->spacing[2];
  const float8 length = sqrt(wx * wx + wy * wy + wz * wz);
  const float8 nx = wx / length, ny = wy / length, nz = wz / length;
  float8 diffuse = (float8)(0.0f), specular = (float8)(0.0f);
  for (int i = 0; i < fx->lightCount && i < VL3_MAX_LIGHTS; ++i) {
    const float3 l = aimed->toLight[i], h = aimed->halfway[i];
    diffuse += fx->lights[i][3] * fabs(nx * l.x + ny * l.y + nz * l.z);
    specular += fx->lights[i][3] * specularPower8(fx, fabs(nx * h.x + ny * h.y + nz * h.z));
  }
  *scale = fx->ambient + fx->diffuse * diffuse;
  *add = specular;
  return lit;
}

#if VL3_LANES == 8 && !VL3_FILTERED && !VL3_SPARSE && !VL3_NEAREST
/* latticeCell on one axis, in lanes: the first corner (float), the fraction, the step (0 flat). */
static float8 latticeAxis8(float8 q, float lo, float hi, float8* fraction, int* step) {
  *fraction = (float8)(0.0f);
  *step = 0;
  if (!(hi > lo)) return (float8)(lo);
  const float8 base = clamp(floor(q), (float8)(lo), (float8)(hi - 1.0f));
  *fraction = clamp(q - base, 0.0f, 1.0f);
  *step = 1;
  return base;
}

#if VL3_GRADIENT == 1 || VL3_GRADIENT == 2
/* The lanes' cells: first corner offsets, fractions, and the offsets to the far corners. */
static int8 latticeCell8(const Sampler* s, const EffectsRay* e, float8 x, float8 y, float8 z, float8* fx, float8* fy,
                         float8* fz, int* dx, int* dy, int* dz) {
  const float8 bx = latticeAxis8(x, e->lo.x, e->hi.x, fx, dx), by = latticeAxis8(y, e->lo.y, e->hi.y, fy, dy);
  const float8 bz = latticeAxis8(z, e->lo.z, e->hi.z, fz, dz);
  *dy *= s->strideY;
  *dz *= s->strideZ;
  return convert_int8(bx) + convert_int8(by) * s->strideY + convert_int8(bz) * s->strideZ;
}
#endif

#if VL3_GRADIENT == 1
static void gatherGradients8(__global const short4* g, int8 index, float8* gx, float8* gy, float8* gz) {
  int at[8];
  float xs[8], ys[8], zs[8];
  vstore8(index, 0, at);
  for (int k = 0; k < 8; ++k) {
    const short4 v = g[at[k]];
    xs[k] = (float)v.x;
    ys[k] = (float)v.y;
    zs[k] = (float)v.z;
  }
  *gx = vload8(0, xs);
  *gy = vload8(0, ys);
  *gz = vload8(0, zs);
}

/* The stored gradients of voxels index and index + 1 of each lane. */
static void gatherGradientPairs8(__global const short4* g, int8 index, float8* gx, float8* gy, float8* gz, float8* hx,
                                 float8* hy, float8* hz) {
  int at[8];
  float xs[8], ys[8], zs[8], xs1[8], ys1[8], zs1[8];
  vstore8(index, 0, at);
  for (int k = 0; k < 8; ++k) {
    const float8 v = convert_float8(vload8(0, (__global const short*)(g + at[k])));
    xs[k] = v.s0;
    ys[k] = v.s1;
    zs[k] = v.s2;
    xs1[k] = v.s4;
    ys1[k] = v.s5;
    zs1[k] = v.s6;
  }
  *gx = vload8(0, xs);
  *gy = vload8(0, ys);
  *gz = vload8(0, zs);
  *hx = vload8(0, xs1);
  *hy = vload8(0, ys1);
  *hz = vload8(0, zs1);
}

/* gradientAt (VL3_GRADIENT 1) in lanes: the stored gradients at the corners, blended. */
static void gradient8(const Sampler* s, VolumeData volume, const Vl3Frame* frame, const EffectsRay* e, float8 x,
                      float8 y, float8 z, float8* gx, float8* gy, float8* gz) {
  float8 fx, fy, fz;
  int dx, dy, dz;
  const int8 o = latticeCell8(s, e, x, y, z, &fx, &fy, &fz, &dx, &dy, &dz);
  const int offsets[8] = {0, dx, dy, dy + dx, dz, dz + dx, dz + dy, dz + dy + dx};
  float8 c[8][3];
  if (dx == 1) /* x-neighbours side by side: one 128-bit load a lane reads both */
    for (int k = 0; k < 8; k += 2)
      gatherGradientPairs8(e->gradients, o + offsets[k], &c[k][0], &c[k][1], &c[k][2], &c[k + 1][0], &c[k + 1][1],
                           &c[k + 1][2]);
  else
    for (int k = 0; k < 8; ++k) gatherGradients8(e->gradients, o + offsets[k], &c[k][0], &c[k][1], &c[k][2]);
  float8 g[3];
  for (int a = 0; a < 3; ++a) {
    const float8 c00 = mix(c[0][a], c[1][a], fx), c10 = mix(c[2][a], c[3][a], fx);
    const float8 c01 = mix(c[4][a], c[5][a], fx), c11 = mix(c[6][a], c[7][a], fx);
    g[a] = mix(mix(c00, c10, fy), mix(c01, c11, fy), fz) * e->fx->gradientScale;
  }
  *gx = g[0];
  *gy = g[1];
  *gz = g[2];
}
#elif VL3_GRADIENT == 2
/* gradientAt (VL3_GRADIENT 2) in lanes: the cell's derivative from its corners; zero in a
   lane where a corner is not finite. */
static void gradient8(const Sampler* s, VolumeData volume, const Vl3Frame* frame, const EffectsRay* e, float8 x,
                      float8 y, float8 z, float8* gx, float8* gy, float8* gz) {
  float8 fx, fy, fz;
  int dx, dy, dz;
  const int8 o = latticeCell8(s, e, x, y, z, &fx, &fy, &fz, &dx, &dy, &dz);
  const float8 c000 = gather8(volume, o), c001 = gather8(volume, o + dx), c010 = gather8(volume, o + dy);
  const float8 c011 = gather8(volume, o + dy + dx), c100 = gather8(volume, o + dz), c101 = gather8(volume, o + dz + dx);
  const float8 c110 = gather8(volume, o + dz + dy), c111 = gather8(volume, o + dz + dy + dx);
  /* cZYX, as gradientAt's c[z][y][x]. */
  *gx = mix(mix(c001 - c000, c011 - c010, fy), mix(c101 - c100, c111 - c110, fy), fz);
  *gy = mix(mix(c010 - c000, c011 - c001, fx), mix(c110 - c100, c111 - c101, fx), fz);
  *gz = mix(mix(c100 - c000, c101 - c001, fx), mix(c110 - c010, c111 - c011, fx), fy);
  const int8 finite = isfinite(c000 + c001 + c010 + c011 + c100 + c101 + c110 + c111);
  *gx = select((float8)(0.0f), *gx, finite);
  *gy = select((float8)(0.0f), *gy, finite);
  *gz = select((float8)(0.0f), *gz, finite);
}
#else
/* gradientAt (VL3_GRADIENT 0) in lanes: central differences, the taps clamped into the
   volume; a flat axis has no difference, a lane with a non-finite one no gradient. */
static void gradient8(const Sampler* s, VolumeData volume, const Vl3Frame* frame, const EffectsRay* e, float8 x,
                      float8 y, float8 z, float8* gx, float8* gy, float8* gz) {
  const float8 p[3] = {x, y, z};
  const float lo[3] = {e->lo.x, e->lo.y, e->lo.z}, hi[3] = {e->hi.x, e->hi.y, e->hi.z};
  float8 g[3];
  int8 finite = (int8)(-1);
  for (int a = 0; a < 3; ++a) {
    float8 below[3] = {x, y, z}, above[3] = {x, y, z};
    below[a] = clamp(p[a] - 1.0f, (float8)(lo[a]), (float8)(hi[a]));
    above[a] = clamp(p[a] + 1.0f, (float8)(lo[a]), (float8)(hi[a]));
    const float8 span = above[a] - below[a];
    const float8 difference = (sampleVolume8(s, volume, frame, above[0], above[1], above[2]) -
                               sampleVolume8(s, volume, frame, below[0], below[1], below[2])) /
                              span;
    const int8 spanned = span > 0.0f;
    finite &= isfinite(difference) | ~spanned;
    g[a] = select((float8)(0.0f), difference, spanned);
  }
  *gx = select((float8)(0.0f), g[0], finite);
  *gy = select((float8)(0.0f), g[1], finite);
  *gz = select((float8)(0.0f), g[2], finite);
}
#endif
#endif
#endif

#if VL3_PREINT
/* Bilinear lookup of the pre-integrated table over (front, back) values. */
static float4 preIntegrated(const EffectsRay* e, float front, float back) {
  __global const Vl3Effects* fx = e->fx;
  const float last = (float)(fx->preSize - 1);
  const float x = clamp((front - fx->preLo) * fx->preScale, 0.0f, last);
  const float y = clamp((back - fx->preLo) * fx->preScale, 0.0f, last);
  const int i = min((int)x, fx->preSize - 2), k = min((int)y, fx->preSize - 2);
  const float fx_ = x - (float)i, fy = y - (float)k;
  __global const float4* row = e->preTable + (size_t)i * (size_t)fx->preSize + (size_t)k;
  __global const float4* next = row + fx->preSize;
  const float4 low = row[0] + fx_ * (next[0] - row[0]);
  const float4 high = row[1] + fx_ * (next[1] - row[1]);
  return low + fy * (high - low);
}

/* The step centred on a sample in two half segments (core's preIntegratedSample). */
static float4 preIntegratedColour(const EffectsRay* e, float before, float value, float after) {
  const float front = isfinite(before) ? (before + value) / 2.0f : value;
  const float back = isfinite(after) ? (value + after) / 2.0f : value;
  const float4 first = preIntegrated(e, front, value), second = preIntegrated(e, value, back);
  return first + (1.0f - first.w) * second;
}
#endif

/* One emission-absorption sample with the effects; true once opaque enough. */
static bool compositeEffects(RayState* ray, const Sampler* s, VolumeData volume, __global const float4* table,
                             const Vl3Frame* frame, const EffectsRay* e, float3 p, float3 delta, float value) {
#if VL3_PREINT
  const float before = sampleVolume(s, volume, frame, clamp(p - delta, e->lo, e->hi));
  const float after = sampleVolume(s, volume, frame, clamp(p + delta, e->lo, e->hi));
  float4 c = preIntegratedColour(e, before, value, after);
#else
  const float x = fmin(fmax((value - frame->tableLo) * frame->tableScale, 0.0f), frame->tableLast);
  const int i = (int)x;
  float4 c = table[i] + (x - (float)i) * (table[i + 1] - table[i]);
#endif
#if VL3_SHADE
  c.xyz = shade(s, volume, frame, e, c.xyz, c.w, p);
#endif
  ray->colour += ray->transmittance * c.xyz;
  ray->transmittance -= ray->transmittance * c.w;
  ++ray->taken;
  return ray->transmittance <= frame->minTransmittance;
}

/* MIP: the table (the host's unit-distance one) at the largest finite unclipped value. */
static void marchMaximum(RayState* ray, const Sampler* s, VolumeData volume, __global const float4* table,
                         const Vl3Frame* frame, const EffectsRay* e, float3 start, float3 delta, int count) {
  float highest = -INFINITY;
  for (int j = 0; j < count; ++j) {
    const float3 p = start + (float)j * delta;
    if (clipped(e, p)) continue;
    ++ray->taken;
    const float v = sampleVolume(s, volume, frame, p);
    if (isfinite(v)) highest = fmax(highest, v);
  }
  if (!isfinite(highest)) return;
  const float x = fmin(fmax((highest - frame->tableLo) * frame->tableScale, 0.0f), frame->tableLast);
  const int i = (int)x;
  const float4 c = table[i] + (x - (float)i) * (table[i + 1] - table[i]);
  ray->colour = c.xyz;
  ray->transmittance = 1.0f - c.w;
}

/* Isosurface: the first crossing between consecutive samples (the one before the first
   owned sample included), refined by bisection, shaded, opaque. True on a hit. */
static bool marchIso(RayState* ray, const Sampler* s, VolumeData volume, const Vl3Frame* frame, const EffectsRay* e,
                     float3 start, float3 delta, int count) {
  const float iso = e->fx->iso;
  float before = 0.0f;
  bool haveBefore = false;
  const float3 previous = start - delta;
  if (inVolume(e, previous) && !clipped(e, previous)) {
    before = sampleVolume(s, volume, frame, previous);
    haveBefore = isfinite(before);
  }
  for (int j = 0; j < count; ++j) {
    const float3 p = start + (float)j * delta;
    if (clipped(e, p)) {
      haveBefore = false;
      continue;
    }
    ++ray->taken;
    const float v = sampleVolume(s, volume, frame, p);
    if (!isfinite(v)) {
      haveBefore = false;
      continue;
    }
    if (haveBefore && ((before < iso) != (v < iso) || v == iso)) {
      float j0 = (float)j - 1.0f, j1 = (float)j;
      const bool rising = sampleVolume(s, volume, frame, start + j0 * delta) < iso;
      for (int i = 0; i < 24; ++i) {
        const float middle = (j0 + j1) / 2.0f;
        if ((sampleVolume(s, volume, frame, start + middle * delta) < iso) == rising)
          j0 = middle;
        else
          j1 = middle;
      }
      float3 rgb = (float3)(e->fx->isoColour[0], e->fx->isoColour[1], e->fx->isoColour[2]);
#if VL3_SHADE
      rgb = shade(s, volume, frame, e, rgb, 1.0f, start + ((j0 + j1) / 2.0f) * delta);
#endif
      ray->colour += ray->transmittance * rgb;
      ray->transmittance = 0.0f;
      return true;
    }
    before = v;
    haveBefore = true;
  }
  return false;
}
#endif

#if VL3_LANES == 8 && VL3_EFFECTS && VL3_MODE == 0 && !VL3_FILTERED && !VL3_SPARSE && !VL3_NEAREST
#define VL3_EFFECTS8 1
/* Emission-absorption with the effects (shading, clip planes, pre-integration, jitter) in
   groups of eight samples of *first .. last, compositeEffects' rules lane by lane; *first moves
   past the groups taken. True once the ray is opaque enough. */
static bool marchEffects8(RayState* ray, const Sampler* s, VolumeData volume, __global const float4* table,
                          const Vl3Frame* frame, const EffectsRay* e, float3 start, float3 delta, int* first,
                          int last) {
#if VL3_SHADE
  const AimedLights aimed = aimLights(e->fx, e->toEye);
#endif
  const float8 lane = (float8)(0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f);
  for (; *first + 7 <= last; *first += 8) {
    const float8 jf = (float8)((float)*first) + lane;
    const float8 x = start.x + jf * delta.x, y = start.y + jf * delta.y, z = start.z + jf * delta.z;
    int8 unclipped = (int8)(-1);
#if VL3_CLIP
    for (int i = 0; i < e->fx->planeCount; ++i)
      unclipped &= ~(e->planes[i][0] * x + e->planes[i][1] * y + e->planes[i][2] * z > e->planes[i][3]);
#endif
    const float8 value = sampleVolume8(s, volume, frame, x, y, z);
    int taken[8], finite[8];
    vstore8(unclipped, 0, taken);
    vstore8(isfinite(value), 0, finite);
    float4 c[8];
#if VL3_PREINT
    /* Both neighbours, clamped into the volume as compositeEffects clamps them. */
    float values[8], befores[8], afters[8];
    vstore8(value, 0, values);
    vstore8(sampleVolume8(s, volume, frame, clamp(x - delta.x, e->lo.x, e->hi.x), clamp(y - delta.y, e->lo.y, e->hi.y),
                          clamp(z - delta.z, e->lo.z, e->hi.z)),
            0, befores);
    vstore8(sampleVolume8(s, volume, frame, clamp(x + delta.x, e->lo.x, e->hi.x), clamp(y + delta.y, e->lo.y, e->hi.y),
                          clamp(z + delta.z, e->lo.z, e->hi.z)),
            0, afters);
    for (int k = 0; k < 8; ++k) c[k] = preIntegratedColour(e, befores[k], values[k], afters[k]);
#else
    float positions[8];
    vstore8(fmin(fmax((value - frame->tableLo) * frame->tableScale, 0.0f), frame->tableLast), 0, positions);
    for (int k = 0; k < 8; ++k) {
      const int i = (int)positions[k];
      c[k] = table[i] + (positions[k] - (float)i) * (table[i + 1] - table[i]);
    }
#endif
#if VL3_SHADE
    /* A group with nothing visible adds nothing lit: no gradient, no lighting. */
    bool visible = false;
    for (int k = 0; k < 8; ++k) visible |= taken[k] && finite[k] && c[k].w > 0.0f;
    float scales[8], adds[8];
    int lit[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    if (visible) {
      float8 gx, gy, gz, scale, add;
      gradient8(s, volume, frame, e, x, y, z, &gx, &gy, &gz);
      vstore8(light8(e->fx, &aimed, gx, gy, gz, &scale, &add), 0, lit);
      vstore8(scale, 0, scales);
      vstore8(add, 0, adds);
    }
#endif
    for (int k = 0; k < 8; ++k) {
      if (!taken[k]) continue;
      ++ray->taken; /* every unclipped sample counts, a non-finite one too */
      if (!finite[k]) continue;
      float4 colour = c[k];
#if VL3_SHADE
      if (lit[k] && colour.w > 0.0f) colour.xyz = litColour(e->fx, colour.xyz, colour.w, scales[k], adds[k]);
#endif
      ray->colour += ray->transmittance * colour.xyz;
      ray->transmittance -= ray->transmittance * colour.w;
      if (ray->transmittance <= frame->minTransmittance) return true;
    }
  }
  return false;
}
#endif

static bool march(RayState* ray, const Sampler* s, VolumeData volume, __global const float4* table,
                  const Vl3Frame* frame, float3 start, float3 delta, int first, int last, const void* effects) {
  int j = first;
#if VL3_EFFECTS8
  if (marchEffects8(ray, s, volume, table, frame, (const EffectsRay*)effects, start, delta, &j, last)) return true;
#endif
#if VL3_LANES == 8 && !VL3_EFFECTS
  const float8 lane = (float8)(0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f);
  for (; j + 7 <= last; j += 8) {
    const float8 jf = (float8)((float)j) + lane;
    const float8 value = sampleVolume8(s, volume, frame, start.x + jf * delta.x, start.y + jf * delta.y,
                                       start.z + jf * delta.z);
    const float8 x = fmin(fmax((value - frame->tableLo) * frame->tableScale, 0.0f), frame->tableLast);
    float xs[8];
    vstore8(x, 0, xs);
#if VL3_VOXEL_IS_FLOAT
    int finite[8];
    vstore8(isfinite(value), 0, finite);
#endif
    for (int k = 0; k < 8; ++k) {
#if VL3_VOXEL_IS_FLOAT
      if (!finite[k]) continue;
#endif
      if (composite(ray, table, frame, xs[k])) return true;
    }
  }
#endif
  for (; j <= last; ++j) {
    const float jf = (float)j;
    const float3 p = (float3)(start.x + jf * delta.x, start.y + jf * delta.y, start.z + jf * delta.z);
#if VL3_EFFECTS
    if (clipped((const EffectsRay*)effects, p)) continue;
#endif
    const float value = sampleVolume(s, volume, frame, p);
#if VL3_VOXEL_IS_FLOAT
    if (!isfinite(value)) {
#if VL3_EFFECTS
      ++ray->taken; /* the effects path counts every unclipped sample, as the CPU backends do */
#endif
      continue;
    }
#endif
#if VL3_EFFECTS
    if (compositeEffects(ray, s, volume, table, frame, (const EffectsRay*)effects, p, delta, value)) return true;
#else
    if (composite(ray, table, frame, fmin(fmax((value - frame->tableLo) * frame->tableScale, 0.0f), frame->tableLast)))
      return true;
#endif
  }
  return false;
}

#if VL3_SKIP_EMPTY
/* Walks the macro-cells a ray crosses, front to back, in units of the sample index j
   (an incremental 3D DDA, as the tbb backend's). Samples near a face may be credited to
   the neighbouring cell; the cells' one-voxel padding makes that exact. */
typedef struct {
  int cell[3], direction[3];
  float next[3]; /* sample index at which the ray leaves the cell, per axis */
  float step[3]; /* sample indices per cell, per axis */
  int count;
} CellWalk;

static CellWalk startWalk(const Vl3Frame* frame, float3 start, float3 delta, int count) {
  CellWalk w;
  w.count = count;
  const float p[3] = {start.x, start.y, start.z}, d[3] = {delta.x, delta.y, delta.z};
  for (int a = 0; a < 3; ++a) {
    w.cell[a] = clamp((int)(p[a] / (float)VL3_CELL_SIZE), 0, frame->cellGrid[a] - 1);
    if (d[a] == 0.0f) {
      w.next[a] = w.step[a] = INFINITY;
      w.direction[a] = 0;
      continue;
    }
    w.direction[a] = d[a] > 0.0f ? 1 : -1;
    const float face = (float)((d[a] > 0.0f ? w.cell[a] + 1 : w.cell[a]) * VL3_CELL_SIZE);
    w.next[a] = (face - p[a]) / d[a];
    w.step[a] = (float)VL3_CELL_SIZE / fabs(d[a]);
  }
  return w;
}

/* The cell's flag (core's CellFlag): 0 sample it, 1 skip it, 3 skip it as a constant tile. */
static uchar cellFlag(const CellWalk* w, const Vl3Frame* frame, __global const uchar* empty) {
  return empty[w->cell[0] + frame->cellGrid[0] * (w->cell[1] + frame->cellGrid[1] * w->cell[2])];
}
static bool cellEmpty(const CellWalk* w, const Vl3Frame* frame, __global const uchar* empty) {
  return cellFlag(w, frame, empty) != 0;
}

/* The last sample index inside the current cell (may precede the current sample). */
static int cellLastSample(const CellWalk* w) {
  const float exit = fmin(w->next[0], fmin(w->next[1], w->next[2]));
  return exit >= (float)w->count ? w->count - 1 : (int)floor(exit);
}

/* Steps into the next cell along the ray; at the grid's edge the axis stops stepping. */
static void advanceWalk(CellWalk* w, const Vl3Frame* frame) {
  const int a = w->next[0] <= w->next[1] ? (w->next[0] <= w->next[2] ? 0 : 2) : (w->next[1] <= w->next[2] ? 1 : 2);
  const int moved = w->cell[a] + w->direction[a];
  if (moved < 0 || moved >= frame->cellGrid[a]) {
    w->next[a] = INFINITY;
    return;
  }
  w->cell[a] = moved;
  w->next[a] += w->step[a];
}

/* Marches the owned samples cell by cell: empty cells are jumped over, runs of
   consecutive non-empty cells are sampled in one stretch. */
static bool marchSkipping(RayState* ray, const Sampler* s, VolumeData volume, __global const float4* table,
                          __global const uchar* empty, const Vl3Frame* frame, float3 start, float3 delta, int count,
                          uint* skipped, uint* tiles, const void* effects) {
  CellWalk walk = startWalk(frame, start, delta, count);
  int j = 0;
  while (j < count) {
    const uchar flag = cellFlag(&walk, frame, empty);
    if (flag) {
      ++*skipped;
      *tiles += flag >> 1;
      j = max(j, cellLastSample(&walk) + 1); /* a cell may hold no sample at all */
      advanceWalk(&walk, frame);
      continue;
    }
    int runEnd = cellLastSample(&walk);
    advanceWalk(&walk, frame);
    while (runEnd + 1 < count && !cellEmpty(&walk, frame, empty)) {
      runEnd = max(runEnd, cellLastSample(&walk));
      advanceWalk(&walk, frame);
    }
    runEnd = max(runEnd, j);
    if (march(ray, s, volume, table, frame, start, delta, j, runEnd, effects)) return true;
    j = runEnd + 1;
  }
  return false;
}
#endif

/* The pixel's ray offset in [0, 1) of a step: core's jitterFraction, the same integer mix. */
static real jitterFraction(int seed, int px, int py) {
  uint h = (uint)seed * 0x9e3779b9u ^ (uint)px * 0x85ebca6bu ^ (uint)py * 0xc2b2ae35u;
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return (real)(h >> 8) * ((real)1.0 / (real)16777216.0);
}

/* Samples taken and rays terminated early are summed per work-group in local memory,
   then added to one of VL3_COUNTER_SLOTS global slots (the host sums them in 64 bits). */
__kernel void vl3_raycast(VolumeData volume, __global const float4* table, __global const uchar* emptyCells,
                          __global float4* image, __global uint* counters, const Vl3Frame frame,
                          const Vl3RaySetup setup, __global const int* pageBrick, __global const float* pageValue,
                          const Vl3Levels levels, __global const Vl3Effects* effects,
                          __global const float4* preTable, __global const short4* gradients) {
  __local uint groupSamples, groupTerminated, groupSkipped, groupTiles;
  const bool leader = get_local_id(0) == 0 && get_local_id(1) == 0;
  if (leader) {
    groupSamples = 0;
    groupTerminated = 0;
    groupSkipped = 0;
    groupTiles = 0;
  }
  barrier(CLK_LOCAL_MEM_FENCE);
  const int px = (int)get_global_id(0), py = (int)get_global_id(1);
  if (px < frame.width && py < frame.height) {
    const size_t pixel = (size_t)py * (size_t)frame.width + (size_t)px;
    RayState ray;
    ray.taken = 0;
    uint skipped = 0, tiles = 0;
    bool terminated = false;
#if VL3_ACCUMULATE
    const float4 before = image[pixel];
    ray.colour = before.xyz;
    ray.transmittance = 1.0f - before.w;
    terminated = ray.transmittance <= frame.minTransmittance;
#else
    ray.colour = (float3)(0.0f);
    ray.transmittance = 1.0f;
#endif
    LatticeRay lattice = latticeRay(&setup, px, py, &frame);
    Vl3RaySetup raySetup = setup;
#if VL3_JITTER
    /* Every sample moves the pixel's fraction of a step along the ray (core's jitterRay). */
    const real shift = jitterFraction(effects->jitterSeed, px, py) * setup.dt;
    for (int a = 0; a < 3; ++a) lattice.origin[a] = lattice.origin[a] + shift * lattice.direction[a];
    raySetup.tNear = setup.tNear - shift;
#endif
    const long2 span = terminated ? (long2)(0, -1) : ownedSpan(&lattice, &raySetup, &frame);
    if (span.y >= span.x) {
      /* Positions within the ray are stepped in float from the first owned sample. */
      const real t = (real)span.x * setup.dt;
      const float3 start = (float3)((float)(lattice.origin[0] + t * lattice.direction[0] - setup.dataLo[0]),
                                    (float)(lattice.origin[1] + t * lattice.direction[1] - setup.dataLo[1]),
                                    (float)(lattice.origin[2] + t * lattice.direction[2] - setup.dataLo[2]));
      const float3 delta =
          (float3)((float)(lattice.direction[0] * setup.dt), (float)(lattice.direction[1] * setup.dt),
                   (float)(lattice.direction[2] * setup.dt));
      Sampler sampler = makeSampler(&frame);
#if VL3_SPARSE
      sampler.pageBrick = pageBrick;
      sampler.pageValue = pageValue;
      sampler.levels = &levels;
#endif
      const int count = (int)(span.y - span.x + 1);
#if VL3_EFFECTS
      EffectsRay e;
      e.fx = effects;
      e.preTable = preTable;
      e.gradients = gradients;
      const float dataLo[3] = {(float)setup.dataLo[0], (float)setup.dataLo[1], (float)setup.dataLo[2]};
      for (int i = 0; i < effects->planeCount && i < VL3_MAX_PLANES; ++i) {
        for (int a = 0; a < 3; ++a) e.planes[i][a] = effects->planes[i][a];
        e.planes[i][3] = effects->planes[i][3] - (effects->planes[i][0] * dataLo[0] + effects->planes[i][1] * dataLo[1] +
                                                   effects->planes[i][2] * dataLo[2]);
      }
      e.lo = (float3)(-dataLo[0], -dataLo[1], -dataLo[2]);
      e.hi = (float3)(effects->last[0] - dataLo[0], effects->last[1] - dataLo[1], effects->last[2] - dataLo[2]);
      e.toEye = -normalize((float3)((float)(lattice.direction[0] * setup.spacing[0]),
                                    (float)(lattice.direction[1] * setup.spacing[1]),
                                    (float)(lattice.direction[2] * setup.spacing[2])));
      const void* fxRay = &e;
#else
      const void* fxRay = 0;
#endif
#if VL3_EFFECTS && VL3_MODE == 1
      marchMaximum(&ray, &sampler, volume, table, &frame, &e, start, delta, count);
#elif VL3_EFFECTS && VL3_MODE == 2
      terminated = marchIso(&ray, &sampler, volume, &frame, &e, start, delta, count);
#elif VL3_SKIP_EMPTY
#if VL3_PREINT
      /* The cells were classified by the pre-integrated table for neighbours within the cells
         around (MacroCells' kMaxPreIntegratedStep): a longer step must not skip them. */
      if (fmax(fabs(delta.x), fmax(fabs(delta.y), fabs(delta.z))) > (float)(VL3_CELL_SIZE - 1))
        terminated = march(&ray, &sampler, volume, table, &frame, start, delta, 0, count - 1, fxRay);
      else
#endif
        terminated = marchSkipping(&ray, &sampler, volume, table, emptyCells, &frame, start, delta, count, &skipped,
                                   &tiles, fxRay);
#else
      terminated = march(&ray, &sampler, volume, table, &frame, start, delta, 0, count - 1, fxRay);
#endif
    }
    image[pixel] = (float4)(ray.colour, 1.0f - ray.transmittance);
    if (ray.taken) atomic_add(&groupSamples, ray.taken);
    if (terminated && ray.taken) atomic_inc(&groupTerminated);
    if (skipped) atomic_add(&groupSkipped, skipped);
    if (tiles) atomic_add(&groupTiles, tiles);
  }
  barrier(CLK_LOCAL_MEM_FENCE);
  if (leader) {
    const uint slot = (uint)(get_group_id(0) + get_group_id(1) * get_num_groups(0)) % VL3_COUNTER_SLOTS;
    atomic_add(&counters[slot], groupSamples);
    atomic_add(&counters[VL3_COUNTER_SLOTS + slot], groupTerminated);
    atomic_add(&counters[2 * VL3_COUNTER_SLOTS + slot], groupSkipped);
    atomic_add(&counters[3 * VL3_COUNTER_SLOTS + slot], groupTiles);
  }
}
