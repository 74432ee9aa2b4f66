/* Ray casting of one brick, one work-item per pixel. The host prepends raycast_shared.h
   and builds one variant per feature set with -D options (cached per device):
   VL3_FP64 (rays set up in double), VL3_VOXEL (stored type), VL3_VOXEL_IS_FLOAT,
   VL3_FILTERED (image sampling instead of exact trilinear), VL3_ACCUMULATE (continue
   the pixel's earlier bricks), VL3_EARLY_TERMINATION, VL3_INDEX (int or long offsets). */
#line 7 "raycast.cl" /* compiler messages name this file's own lines */

/* Ray setup follows core's double arithmetic operation by operation (RayGenerator,
   toLattice, ownedSpan); contraction into fma would change which samples a block owns. */
#pragma OPENCL FP_CONTRACT OFF

#if VL3_FP64
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double real;
#else
typedef float real;
#endif

VL3_DEFINE_RAY_SETUP(Vl3RaySetup, real)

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

#if VL3_FILTERED
#define VolumeData __read_only image3d_t

__constant sampler_t linearSampler = CLK_NORMALIZED_COORDS_FALSE | CLK_ADDRESS_CLAMP_TO_EDGE | CLK_FILTER_LINEAR;

/* The device's filtered sampling; texel centres sit at i + 0.5. */
static float sampleVolume(VolumeData volume, const Vl3Frame* frame, float3 p) {
  const float texel = read_imagef(volume, linearSampler, (float4)(p.x + 0.5f, p.y + 0.5f, p.z + 0.5f, 0.0f)).x;
  return texel * frame->valueScale + frame->valueOffset;
}
#else
#define VolumeData __global const VL3_VOXEL*

/* Exact trilinear interpolation in brick-local voxel coordinates, as the CPU backends. */
static float sampleVolume(VolumeData volume, const Vl3Frame* frame, float3 p) {
  const int nx = frame->dims[0], ny = frame->dims[1], nz = frame->dims[2];
  const int ix = clamp((int)p.x, 0, max(nx - 2, 0));
  const int iy = clamp((int)p.y, 0, max(ny - 2, 0));
  const int iz = clamp((int)p.z, 0, max(nz - 2, 0));
  const float fx = nx > 1 ? p.x - (float)ix : 0.0f;
  const float fy = ny > 1 ? p.y - (float)iy : 0.0f;
  const float fz = nz > 1 ? p.z - (float)iz : 0.0f;
  const VL3_INDEX strideY = (VL3_INDEX)nx, strideZ = (VL3_INDEX)nx * (VL3_INDEX)ny;
  const VL3_INDEX dx = nx > 1 ? 1 : 0, dy = ny > 1 ? strideY : 0, dz = nz > 1 ? strideZ : 0;
  VolumeData v = volume + ((VL3_INDEX)ix + strideY * (VL3_INDEX)iy + strideZ * (VL3_INDEX)iz);
  const float v000 = (float)v[0], v100 = (float)v[dx], v010 = (float)v[dy], v110 = (float)v[dy + dx];
  const float v001 = (float)v[dz], v101 = (float)v[dz + dx], v011 = (float)v[dz + dy], v111 = (float)v[dz + dy + dx];
  const float c00 = v000 + fx * (v100 - v000);
  const float c10 = v010 + fx * (v110 - v010);
  const float c01 = v001 + fx * (v101 - v001);
  const float c11 = v011 + fx * (v111 - v011);
  const float c0 = c00 + fy * (c10 - c00);
  const float c1 = c01 + fy * (c11 - c01);
  return c0 + fz * (c1 - c0);
}
#endif

/* Samples taken and rays terminated early are summed per work-group in local memory,
   then added to one of VL3_COUNTER_SLOTS global slots (the host sums them in 64 bits). */
__kernel void vl3_raycast(VolumeData volume, __global const float4* table, __global float4* image,
                          __global uint* counters, const Vl3Frame frame, const Vl3RaySetup setup) {
  __local uint groupSamples, groupTerminated;
  const bool leader = get_local_id(0) == 0 && get_local_id(1) == 0;
  if (leader) {
    groupSamples = 0;
    groupTerminated = 0;
  }
  barrier(CLK_LOCAL_MEM_FENCE);
  const int px = (int)get_global_id(0), py = (int)get_global_id(1);
  if (px < frame.width && py < frame.height) {
    const size_t pixel = (size_t)py * (size_t)frame.width + (size_t)px;
    uint taken = 0;
    bool terminated = false;
#if VL3_ACCUMULATE
    const float4 before = image[pixel];
    float3 colour = before.xyz;
    float transmittance = 1.0f - before.w;
#if VL3_EARLY_TERMINATION
    terminated = transmittance <= frame.minTransmittance;
#endif
#else
    float3 colour = (float3)(0.0f);
    float transmittance = 1.0f;
#endif
    const LatticeRay ray = latticeRay(&setup, px, py, &frame);
    const long2 span = terminated ? (long2)(0, -1) : ownedSpan(&ray, &setup, &frame);
    if (span.y >= span.x) {
      /* Positions within the ray are stepped in float from the first owned sample. */
      const real t = (real)span.x * setup.dt;
      const float3 start = (float3)((float)(ray.origin[0] + t * ray.direction[0] - setup.dataLo[0]),
                                    (float)(ray.origin[1] + t * ray.direction[1] - setup.dataLo[1]),
                                    (float)(ray.origin[2] + t * ray.direction[2] - setup.dataLo[2]));
      const float3 delta = (float3)((float)(ray.direction[0] * setup.dt), (float)(ray.direction[1] * setup.dt),
                                    (float)(ray.direction[2] * setup.dt));
      const long count = span.y - span.x + 1;
      for (long j = 0; j < count; ++j) {
        const float jf = (float)j;
        const float3 p = (float3)(start.x + jf * delta.x, start.y + jf * delta.y, start.z + jf * delta.z);
        const float value = sampleVolume(volume, &frame, p);
#if VL3_VOXEL_IS_FLOAT
        if (!isfinite(value)) continue; /* documented policy: non-finite data is transparent */
#endif
        const float x = fmin(fmax((value - frame.tableLo) * frame.tableScale, 0.0f), frame.tableLast);
        const int i = (int)x;
        const float f = x - (float)i;
        const float4 low = table[i], high = table[i + 1];
        const float4 c = low + f * (high - low);
        colour += transmittance * c.xyz;
        transmittance *= 1.0f - c.w;
        ++taken;
#if VL3_EARLY_TERMINATION
        if (transmittance <= frame.minTransmittance) {
          terminated = true;
          break;
        }
#endif
      }
    }
    image[pixel] = (float4)(colour, 1.0f - transmittance);
    if (taken) atomic_add(&groupSamples, taken);
    if (terminated && taken) atomic_inc(&groupTerminated);
  }
  barrier(CLK_LOCAL_MEM_FENCE);
  if (leader) {
    const uint slot = (uint)(get_group_id(0) + get_group_id(1) * get_num_groups(0)) % VL3_COUNTER_SLOTS;
    atomic_add(&counters[slot], groupSamples);
    atomic_add(&counters[VL3_COUNTER_SLOTS + slot], groupTerminated);
  }
}
