/* Ray casting of one brick, one fragment per pixel. The host prepends a #define prelude
   (VL3_FILTERED, VL3_NEAREST, VL3_VOXEL_IS_FLOAT, VL3_SKIP_EMPTY, VL3_SPARSE, VL3_EFFECTS with
   VL3_MODE 0 emission-absorption, 1 MIP, 2 isosurface, VL3_SHADE, VL3_CLIP, VL3_JITTER,
   VL3_PREINT) and render's device/layout.h (the blocks it shares with the host); each variant
   is compiled once per context. Rays and owned samples follow core's double arithmetic. */
layout(binding = VL3_UNIT_VOLUME) uniform sampler3D volume;
layout(binding = VL3_UNIT_TABLE) uniform sampler1D table;
layout(std430, binding = VL3_BUFFER_COUNTERS) buffer Counters { uint counters[]; };
layout(location = 0) out vec4 colour;

Vl3GlFrame frame; /* this draw's frame (frameBlock.stored), set first in main */

struct LatticeRay {
  dvec3 origin;     /* index-space position at t = 0 */
  dvec3 direction;  /* index-space displacement per world unit */
};

dvec3 boxLo() { return dvec3(frame.boxLo[0], frame.boxLo[1], frame.boxLo[2]); }
double rayNear; /* frame.tNear, moved with the samples by jitter */
dvec3 boxHi() { return dvec3(frame.boxHi[0], frame.boxHi[1], frame.boxHi[2]); }

/* As RayGenerator::ray and toLattice, operation by operation ("precise": no fma). */
LatticeRay latticeRay(int px, int py) {
  precise double sx = (2.0LF * (double(px) + 0.5LF) / double(frame.width) - 1.0LF) * frame.halfWidth;
  precise double sy = (1.0LF - 2.0LF * (double(py) + 0.5LF) / double(frame.height)) * frame.halfHeight;
  const dvec3 eye = dvec3(frame.eye[0], frame.eye[1], frame.eye[2]);
  const dvec3 forward = dvec3(frame.forward[0], frame.forward[1], frame.forward[2]);
  const dvec3 right = dvec3(frame.right[0], frame.right[1], frame.right[2]);
  const dvec3 up = dvec3(frame.up[0], frame.up[1], frame.up[2]);
  precise dvec3 origin, direction;
  if (frame.perspective != 0) {
    precise dvec3 across = forward + sx * right;
    direction = across + sy * up;
    precise double squared = direction.x * direction.x + direction.y * direction.y + direction.z * direction.z;
    direction = direction * (1.0LF / sqrt(squared));
    origin = eye;
  } else {
    precise dvec3 across = eye + sx * right;
    origin = across + sy * up;
    direction = forward;
  }
  LatticeRay ray;
  const dvec3 gridOrigin = dvec3(frame.gridOrigin[0], frame.gridOrigin[1], frame.gridOrigin[2]);
  const dvec3 spacing = dvec3(frame.spacing[0], frame.spacing[1], frame.spacing[2]);
  ray.origin = (origin - gridOrigin) / spacing;
  ray.direction = direction / spacing;
  return ray;
}

bool owned(LatticeRay ray, int k) {
  precise double t = double(k) * frame.dt;
  if (!(t >= rayNear)) return false;
  precise dvec3 p = ray.origin + t * ray.direction;
  const dvec3 lo = boxLo(), hi = boxHi();
  const bvec3 closed = bvec3(frame.closedHi[0] != 0, frame.closedHi[1] != 0, frame.closedHi[2] != 0);
  for (int a = 0; a < 3; ++a) {
    if (!(p[a] >= lo[a])) return false;
    if (closed[a] ? !(p[a] <= hi[a]) : !(p[a] < hi[a])) return false;
  }
  return true;
}

/* The ray's interval in the box widened far beyond rounding; false when it misses. */
bool candidateInterval(LatticeRay ray, out double t0, out double t1) {
  const double margin = 1e-6LF;
  t0 = -1e300LF;
  t1 = 1e300LF;
  const dvec3 lo = boxLo(), hi = boxHi();
  for (int a = 0; a < 3; ++a) {
    if (ray.direction[a] == 0.0LF) {
      if (ray.origin[a] < lo[a] - margin || ray.origin[a] > hi[a] + margin) return false;
      continue;
    }
    double ta = (lo[a] - margin - ray.origin[a]) / ray.direction[a];
    double tb = (hi[a] + margin - ray.origin[a]) / ray.direction[a];
    t0 = max(t0, min(ta, tb));
    t1 = min(t1, max(ta, tb));
  }
  t0 = max(t0, rayNear);
  return t0 <= t1;
}

/* Binary search from an owned sample towards one known not owned. */
int ownedEdge(LatticeRay ray, int inside, int outside) {
  while (abs(inside - outside) > 1) {
    const int m = inside + (outside - inside) / 2;
    if (owned(ray, m))
      inside = m;
    else
      outside = m;
  }
  return inside;
}

/* First and last owned sample (last < first: none), as core's ownedSpan. */
ivec2 ownedSpan(LatticeRay ray) {
  double t0, t1;
  if (!candidateInterval(ray, t0, t1)) return ivec2(0, -1);
  const int kLo = int(floor(t0 / frame.dt)) - 2, kHi = int(ceil(t1 / frame.dt)) + 2;
  int inside = kLo + (kHi - kLo) / 2;
  if (!owned(ray, inside)) {
    inside = -1;
    for (int k = kLo; k <= kHi && inside < 0; ++k)
      if (owned(ray, k)) inside = k;
  }
  if (inside < 0) return ivec2(0, -1);
  return ivec2(ownedEdge(ray, inside, kLo), ownedEdge(ray, inside, kHi));
}

#if VL3_SPARSE
/* A sparse or AMR field in storage buffers (core's SparseField): bricks of 9^3 floats, the
   page tables, and the levels (device/layout.h). Positions are on the field's lattice
   (dataLo: its first point, global). */
layout(std430, binding = VL3_BUFFER_BRICKS) readonly buffer Bricks { float brickVoxels[]; };
layout(std430, binding = VL3_BUFFER_PAGE_BRICK) readonly buffer PageBrick { int pageBrick[]; };
layout(std430, binding = VL3_BUFFER_PAGE_VALUE) readonly buffer PageValue { float pageValue[]; };
const int kBrickSide = VL3_BRICK_SIDE;

float sampleLevel(int l, vec3 p) {
  const ivec3 dims = ivec3(levels.dims[l][0], levels.dims[l][1], levels.dims[l][2]);
  const ivec3 pages = ivec3(levels.pages[l][0], levels.pages[l][1], levels.pages[l][2]);
  const vec3 scale = vec3(levels.scale[l][0], levels.scale[l][1], levels.scale[l][2]);
  const vec3 offset = vec3(levels.offset[l][0], levels.offset[l][1], levels.offset[l][2]);
  precise vec3 q = p * scale;
  q = clamp(q + offset, vec3(0.0), vec3(dims - 1));
  const ivec3 i = min(ivec3(q), dims - 2);
  const vec3 f = q - vec3(i);
  const ivec3 page = i / VL3_CELL_SIZE, within = i - page * VL3_CELL_SIZE;
  const int index = levels.firstPage[l] + page.x + pages.x * (page.y + pages.y * page.z);
  const int brick = pageBrick[index];
  if (brick < 0) return pageValue[index];
  const int dy = kBrickSide, dz = kBrickSide * kBrickSide;
  const int o = brick * dz * kBrickSide + within.x + dy * within.y + dz * within.z;
  const float c00 = brickVoxels[o] + f.x * (brickVoxels[o + 1] - brickVoxels[o]);
  const float c10 = brickVoxels[o + dy] + f.x * (brickVoxels[o + dy + 1] - brickVoxels[o + dy]);
  const float c01 = brickVoxels[o + dz] + f.x * (brickVoxels[o + dz + 1] - brickVoxels[o + dz]);
  const float c11 = brickVoxels[o + dz + dy] + f.x * (brickVoxels[o + dz + dy + 1] - brickVoxels[o + dz + dy]);
  const float c0 = c00 + f.y * (c10 - c00), c1 = c01 + f.y * (c11 - c01);
  return c0 + f.z * (c1 - c0);
}

/* The finest level with data at p (a NaN corner falls back to the next coarser one). */
float sampleVolume(vec3 p) {
#if VL3_NEAREST
  p = floor(p + 0.5); /* the interpolant at the nearest lattice point */
#endif
  for (int l = levels.count - 1; l >= 0; --l) {
    const float v = sampleLevel(l, p);
    if (!isnan(v)) return v;
  }
  return intBitsToFloat(0x7fc00000);
}
#elif VL3_FILTERED
/* The texture unit's filtering (GL_LINEAR); texel centres sit at i + 0.5. */
float sampleVolume(vec3 p) {
  const vec3 dims = vec3(frame.dims[0], frame.dims[1], frame.dims[2]);
  return texture(volume, (p + 0.5) / dims).r * frame.valueScale + frame.valueOffset;
}
#else
/* Exact trilinear interpolation from texel fetches, as the CPU backends. */
float sampleVolume(vec3 p) {
#if VL3_NEAREST
  p = floor(p + 0.5); /* the interpolant at the nearest lattice point is that voxel */
#endif
  const ivec3 last = max(ivec3(frame.dims[0], frame.dims[1], frame.dims[2]) - 2, ivec3(0));
  const ivec3 i = clamp(ivec3(p), ivec3(0), last);
  const bvec3 thick = greaterThan(ivec3(frame.dims[0], frame.dims[1], frame.dims[2]), ivec3(1));
  const vec3 f = mix(vec3(0.0), p - vec3(i), thick);
  const ivec3 d = ivec3(thick);
  float v000 = texelFetch(volume, i, 0).r, v100 = texelFetch(volume, i + ivec3(d.x, 0, 0), 0).r;
  float v010 = texelFetch(volume, i + ivec3(0, d.y, 0), 0).r, v110 = texelFetch(volume, i + ivec3(d.x, d.y, 0), 0).r;
  float v001 = texelFetch(volume, i + ivec3(0, 0, d.z), 0).r, v101 = texelFetch(volume, i + ivec3(d.x, 0, d.z), 0).r;
  float v011 = texelFetch(volume, i + ivec3(0, d.y, d.z), 0).r, v111 = texelFetch(volume, i + d, 0).r;
  const float c00 = v000 + f.x * (v100 - v000), c10 = v010 + f.x * (v110 - v010);
  const float c01 = v001 + f.x * (v101 - v001), c11 = v011 + f.x * (v111 - v011);
  const float c0 = c00 + f.y * (c10 - c00), c1 = c01 + f.y * (c11 - c01);
  return (c0 + f.z * (c1 - c0)) * frame.valueScale + frame.valueOffset;
}
#endif

/* The ray's running colour, transmittance and sample count. */
vec3 sum = vec3(0.0);
float transmittance = 1.0;
uint taken = 0u;

/* The table's colour and alpha at a data value; low + f (high - low), as the other
   backends (GLSL's mix is low (1 - f) + high f). */
vec4 tableAt(float value) {
  const int tableSize = textureSize(table, 0);
  const float x = min(max((value - frame.tableLo) * frame.tableScale, 0.0), frame.tableLast);
  const int e = int(x);
  const vec4 low = texelFetch(table, e, 0), high = texelFetch(table, min(e + 1, tableSize - 1), 0);
  return low + (x - float(e)) * (high - low);
}

#if VL3_EFFECTS
/* The ray's effect constants in this brick's sample coordinates (set in main). */
vec4 planes[VL3_MAX_PLANES];
vec3 volumeLo, volumeHi, toEye;

bool clipped(vec3 p) {
#if VL3_CLIP
  for (int i = 0; i < fx.planeCount; ++i)
    if (dot(planes[i].xyz, p) > planes[i].w) return true;
#endif
  return false;
}

bool inVolume(vec3 p) { return all(greaterThanEqual(p, volumeLo)) && all(lessThanEqual(p, volumeHi)); }

#if VL3_SHADE
/* The cell p's interpolant blends on the lattice [volumeLo, volumeHi] (gradients.hpp's
   latticeCell): its first corner, the fractions and the step to the far corner (0 on a flat axis). */
void latticeCell(vec3 p, out vec3 base, out vec3 fraction, out vec3 step) {
  for (int a = 0; a < 3; ++a) {
    base[a] = volumeLo[a];
    fraction[a] = 0.0;
    step[a] = 0.0;
    if (!(volumeHi[a] > volumeLo[a])) continue;
    base[a] = clamp(floor(p[a]), volumeLo[a], volumeHi[a] - 1.0);
    fraction[a] = clamp(p[a] - base[a], 0.0, 1.0);
    step[a] = 1.0;
  }
}

#if VL3_GRADIENT == 1
layout(binding = VL3_UNIT_GRADIENTS) uniform isampler3D gradients;

/* The stored gradients at the cell's corners blended like the data (gradients.hpp's
   interpolatedGradient); positions are brick-local, as the gradient texture. */
vec3 gradientAt(vec3 p) {
#if VL3_NEAREST
  p = floor(p + 0.5); /* nearest-point sampling reads the nearest voxel's gradient */
#endif
  vec3 base, f, d;
  latticeCell(p, base, f, d);
  const ivec3 i = ivec3(base), s = ivec3(d);
  const vec3 c000 = vec3(texelFetch(gradients, i, 0).xyz), c100 = vec3(texelFetch(gradients, i + ivec3(s.x, 0, 0), 0).xyz);
  const vec3 c010 = vec3(texelFetch(gradients, i + ivec3(0, s.y, 0), 0).xyz);
  const vec3 c110 = vec3(texelFetch(gradients, i + ivec3(s.x, s.y, 0), 0).xyz);
  const vec3 c001 = vec3(texelFetch(gradients, i + ivec3(0, 0, s.z), 0).xyz);
  const vec3 c101 = vec3(texelFetch(gradients, i + ivec3(s.x, 0, s.z), 0).xyz);
  const vec3 c011 = vec3(texelFetch(gradients, i + ivec3(0, s.y, s.z), 0).xyz), c111 = vec3(texelFetch(gradients, i + s, 0).xyz);
  const vec3 c00 = c000 + f.x * (c100 - c000), c10 = c010 + f.x * (c110 - c010);
  const vec3 c01 = c001 + f.x * (c101 - c001), c11 = c011 + f.x * (c111 - c011);
  const vec3 c0 = c00 + f.y * (c10 - c00), c1 = c01 + f.y * (c11 - c01);
  return (c0 + f.z * (c1 - c0)) * fx.gradientScale;
}
#elif VL3_GRADIENT == 2
/* The value at a lattice point: the voxel (texel) itself, or the sparse field's point. */
float latticeValue(vec3 q) {
#if VL3_SPARSE
  return sampleVolume(q);
#else
  return texelFetch(volume, ivec3(q), 0).r * frame.valueScale + frame.valueOffset;
#endif
}

/* The derivative of p's trilinear cell from its eight corners (gradients.hpp's
   trilinearGradient); zero if a corner is not finite. */
vec3 gradientAt(vec3 p) {
  vec3 base, f, d;
  latticeCell(p, base, f, d);
  float c[8]; /* x + 2 y + 4 z */
  for (int k = 0; k < 8; ++k) {
    c[k] = latticeValue(base + vec3(float(k & 1), float((k >> 1) & 1), float(k >> 2)) * d);
    if (isnan(c[k]) || isinf(c[k])) return vec3(0.0);
  }
  const float x0 = (c[1] - c[0]) + f.y * ((c[3] - c[2]) - (c[1] - c[0]));
  const float x1 = (c[5] - c[4]) + f.y * ((c[7] - c[6]) - (c[5] - c[4]));
  const float y0 = (c[2] - c[0]) + f.x * ((c[3] - c[1]) - (c[2] - c[0]));
  const float y1 = (c[6] - c[4]) + f.x * ((c[7] - c[5]) - (c[6] - c[4]));
  const float z0 = (c[4] - c[0]) + f.x * ((c[5] - c[1]) - (c[4] - c[0]));
  const float z1 = (c[6] - c[2]) + f.x * ((c[7] - c[3]) - (c[6] - c[2]));
  return vec3(x0 + f.z * (x1 - x0), y0 + f.z * (y1 - y0), z0 + f.y * (z1 - z0));
}
#else
/* Central differences one voxel either side, taps clamped into the volume (core's centralGradient). */
vec3 gradientAt(vec3 p) {
  vec3 g = vec3(0.0);
  for (int a = 0; a < 3; ++a) {
    vec3 below = p, above = p;
    below[a] = clamp(p[a] - 1.0, volumeLo[a], volumeHi[a]);
    above[a] = clamp(p[a] + 1.0, volumeLo[a], volumeHi[a]);
    const float span = above[a] - below[a];
    if (!(span > 0.0)) continue;
    const float difference = (sampleVolume(above) - sampleVolume(below)) / span;
    if (isnan(difference) || isinf(difference)) return vec3(0.0);
    g[a] = difference;
  }
  return g;
}
#endif

/* Blinn-Phong of a premultiplied colour, lit from both sides, for an index-space gradient g
   (core's shadePremultiplied). */
vec3 shadeGradient(vec3 rgb, float alpha, vec3 g) {
  const float magnitude = length(g);
  if (!(magnitude > 0.0) || magnitude < fx.gradientThreshold) return rgb;
  const vec3 normal = normalize(g / vec3(fx.spacing[0], fx.spacing[1], fx.spacing[2]));
  float diffuse = 0.0, specular = 0.0;
  for (int i = 0; i < fx.lightCount; ++i) {
    const vec3 direction = vec3(fx.lights[i][0], fx.lights[i][1], fx.lights[i][2]);
    const vec3 toLight = all(equal(direction, vec3(0.0))) ? toEye : direction;
    const vec3 halfway = normalize(toLight + toEye);
    diffuse += fx.lights[i][3] * abs(dot(normal, toLight));
    specular += fx.lights[i][3] * pow(abs(dot(normal, halfway)), fx.shininess);
  }
  const vec3 lit = rgb * (fx.ambient + fx.diffuse * diffuse) + vec3(alpha * fx.specular * specular);
  return min(lit, vec3(alpha));
}

vec3 shade(vec3 rgb, float alpha, vec3 p) {
  if (!(alpha > 0.0)) return rgb; /* a transparent sample adds nothing lit: no gradient for it */
  return shadeGradient(rgb, alpha, gradientAt(p));
}
#endif

#if VL3_PREINT
layout(std430, binding = VL3_BUFFER_PRE_TABLE) readonly buffer PreTable { vec4 preTable[]; };

/* Bilinear lookup of the pre-integrated table over (front, back) values. */
vec4 preIntegrated(float front, float back) {
  const float last = float(fx.preSize - 1);
  const float x = clamp((front - fx.preLo) * fx.preScale, 0.0, last);
  const float y = clamp((back - fx.preLo) * fx.preScale, 0.0, last);
  const int i = min(int(x), fx.preSize - 2), k = min(int(y), fx.preSize - 2);
  const float tx = x - float(i), ty = y - float(k);
  const int row = i * fx.preSize + k, next = row + fx.preSize;
  const vec4 low = preTable[row] + tx * (preTable[next] - preTable[row]);
  const vec4 high = preTable[row + 1] + tx * (preTable[next + 1] - preTable[row + 1]);
  return low + ty * (high - low);
}
#endif

/* MIP: the table (the host's unit-distance one) at the largest finite unclipped value. */
void marchMaximum(vec3 start, vec3 delta, int count) {
  float highest = -1.0 / 0.0;
  for (int j = 0; j < count; ++j) {
    const vec3 p = start + float(j) * delta;
    if (clipped(p)) continue;
    ++taken;
    const float v = sampleVolume(p);
    if (!isnan(v) && !isinf(v)) highest = max(highest, v);
  }
  if (isinf(highest)) return;
  const vec4 c = tableAt(highest);
  sum = c.rgb;
  transmittance = 1.0 - c.a;
}

/* Isosurface: the first crossing between consecutive samples (the one before the first
   owned sample included), refined by bisection, shaded, opaque. True on a hit. */
bool marchIso(vec3 start, vec3 delta, int count) {
  float before = 0.0;
  bool haveBefore = false;
  const vec3 previous = start - delta;
  if (inVolume(previous) && !clipped(previous)) {
    before = sampleVolume(previous);
    haveBefore = !isnan(before) && !isinf(before);
  }
  for (int j = 0; j < count; ++j) {
    const vec3 p = start + float(j) * delta;
    if (clipped(p)) {
      haveBefore = false;
      continue;
    }
    ++taken;
    const float v = sampleVolume(p);
    if (isnan(v) || isinf(v)) {
      haveBefore = false;
      continue;
    }
    if (haveBefore && ((before < fx.iso) != (v < fx.iso) || v == fx.iso)) {
      float j0 = float(j) - 1.0, j1 = float(j);
      const bool rising = sampleVolume(start + j0 * delta) < fx.iso;
      for (int i = 0; i < 24; ++i) {
        const float middle = (j0 + j1) / 2.0;
        if ((sampleVolume(start + middle * delta) < fx.iso) == rising)
          j0 = middle;
        else
          j1 = middle;
      }
      vec3 rgb = vec3(fx.isoColour[0], fx.isoColour[1], fx.isoColour[2]);
#if VL3_SHADE
      rgb = shade(rgb, 1.0, start + ((j0 + j1) / 2.0) * delta);
#endif
      sum += transmittance * rgb;
      transmittance = 0.0;
      return true;
    }
    before = v;
    haveBefore = true;
  }
  return false;
}
#endif

/* Samples j = first .. last at start + j delta; true once the ray is opaque enough.
   Non-finite data values are transparent (documented policy). */
bool march(vec3 start, vec3 delta, int first, int last) {
  for (int j = first; j <= last; ++j) {
    const vec3 p = start + float(j) * delta;
#if VL3_EFFECTS
    if (clipped(p)) continue;
#endif
    const float value = sampleVolume(p);
#if VL3_VOXEL_IS_FLOAT
    if (isnan(value) || isinf(value)) {
#if VL3_EFFECTS
      ++taken; /* the effects path counts every unclipped sample, as the CPU backends do */
#endif
      continue;
    }
#endif
#if VL3_PREINT
    /* The step centred on the sample in two half segments (core's preIntegratedSample). */
    const float before = sampleVolume(clamp(p - delta, volumeLo, volumeHi));
    const float after = sampleVolume(clamp(p + delta, volumeLo, volumeHi));
    const float front = isnan(before) || isinf(before) ? value : (before + value) / 2.0;
    const float back = isnan(after) || isinf(after) ? value : (value + after) / 2.0;
    const vec4 first = preIntegrated(front, value), second = preIntegrated(value, back);
    vec4 c = first + (1.0 - first.a) * second;
#else
    vec4 c = tableAt(value);
#endif
#if VL3_SHADE
    c.rgb = shade(c.rgb, c.a, p);
#endif
    sum += transmittance * c.rgb;
    transmittance -= transmittance * c.a; /* T - T a: no bias from rounding 1 - a */
    ++taken;
    if (transmittance <= frame.minTransmittance) return true;
  }
  return false;
}

#if VL3_SKIP_EMPTY
/* Empty-space skipping over core's macro-cells, with the tbb and opencl backends' DDA:
   the cells a ray crosses, front to back, in units of the sample index j. */
layout(binding = VL3_UNIT_EMPTY_CELLS) uniform usampler3D emptyCells;
const int kCellSize = VL3_CELL_SIZE;

ivec3 cell, direction;
vec3 nextExit, cellStep; /* sample index at which the ray leaves the cell; per cell */

void startWalk(vec3 start, vec3 delta) {
  const ivec3 grid = ivec3(frame.cellGrid[0], frame.cellGrid[1], frame.cellGrid[2]);
  for (int a = 0; a < 3; ++a) {
    cell[a] = clamp(int(start[a] / float(kCellSize)), 0, grid[a] - 1);
    if (delta[a] == 0.0) {
      nextExit[a] = cellStep[a] = 1.0 / 0.0;
      direction[a] = 0;
      continue;
    }
    direction[a] = delta[a] > 0.0 ? 1 : -1;
    const float face = float((delta[a] > 0.0 ? cell[a] + 1 : cell[a]) * kCellSize);
    nextExit[a] = (face - start[a]) / delta[a];
    cellStep[a] = float(kCellSize) / abs(delta[a]);
  }
}

/* The cell's flag (core's CellFlag): 0 sample it, 1 skip it, 3 skip it as a constant tile. */
uint cellFlag() { return texelFetch(emptyCells, cell, 0).r; }
bool cellEmpty() { return cellFlag() != 0u; }

int cellLastSample(int count) {
  const float exit = min(nextExit.x, min(nextExit.y, nextExit.z));
  return exit >= float(count) ? count - 1 : int(floor(exit));
}

void advanceWalk() {
  const int a = nextExit.x <= nextExit.y ? (nextExit.x <= nextExit.z ? 0 : 2) : (nextExit.y <= nextExit.z ? 1 : 2);
  const int moved = cell[a] + direction[a];
  if (moved < 0 || moved >= ivec3(frame.cellGrid[0], frame.cellGrid[1], frame.cellGrid[2])[a]) {
    nextExit[a] = 1.0 / 0.0;
    return;
  }
  cell[a] = moved;
  nextExit[a] += cellStep[a];
}

/* Jumps over empty cells; samples runs of consecutive non-empty ones in one stretch. */
bool marchSkipping(vec3 start, vec3 delta, int count, inout uint skipped, inout uint tiles) {
  startWalk(start, delta);
  int j = 0;
  while (j < count) {
    const uint flag = cellFlag();
    if (flag != 0u) {
      ++skipped;
      tiles += flag >> 1u;
      j = max(j, cellLastSample(count) + 1); /* a cell may hold no sample at all */
      advanceWalk();
      continue;
    }
    int runEnd = cellLastSample(count);
    advanceWalk();
    while (runEnd + 1 < count && !cellEmpty()) {
      runEnd = max(runEnd, cellLastSample(count));
      advanceWalk();
    }
    runEnd = max(runEnd, j);
    if (march(start, delta, j, runEnd)) return true;
    j = runEnd + 1;
  }
  return false;
}
#endif

/* The pixel's ray offset in [0, 1) of a step: core's jitterFraction, the same integer mix. */
double jitterFraction(int seed, int px, int py) {
  uint h = uint(seed) * 0x9e3779b9u ^ uint(px) * 0x85ebca6bu ^ uint(py) * 0xc2b2ae35u;
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return double(h >> 8) * (1.0LF / 16777216.0LF);
}

void main() {
  frame = frameBlock.stored;
  const int px = int(gl_FragCoord.x), py = int(gl_FragCoord.y); /* image row py: read back unflipped */
  LatticeRay ray = latticeRay(px, py);
  rayNear = frame.tNear;
#if VL3_JITTER
  /* Every sample moves the pixel's fraction of a step along the ray (core's jitterRay). */
  precise double shift = jitterFraction(fx.jitterSeed, px, py) * frame.dt;
  ray.origin = ray.origin + shift * ray.direction;
  rayNear = frame.tNear - shift;
#endif
  const ivec2 span = ownedSpan(ray);
  bool terminated = false;
  uint skipped = 0u, tiles = 0u;
  if (span.y >= span.x) {
    /* Positions within the ray are stepped in float from the first owned sample. */
    const double t = double(span.x) * frame.dt;
    const dvec3 firstVoxel = dvec3(frame.dataLo[0], frame.dataLo[1], frame.dataLo[2]);
    const vec3 start = vec3(ray.origin + t * ray.direction - firstVoxel);
    const vec3 delta = vec3(ray.direction * frame.dt);
    const int count = span.y - span.x + 1;
#if VL3_EFFECTS
    const vec3 dataLo = vec3(frame.dataLo[0], frame.dataLo[1], frame.dataLo[2]);
    for (int i = 0; i < fx.planeCount && i < VL3_MAX_PLANES; ++i) {
      const vec3 normal = vec3(fx.planes[i][0], fx.planes[i][1], fx.planes[i][2]);
      planes[i] = vec4(normal, fx.planes[i][3] - dot(normal, dataLo));
    }
    volumeLo = -dataLo;
    volumeHi = vec3(fx.last[0], fx.last[1], fx.last[2]) - dataLo;
    const dvec3 spacing = dvec3(frame.spacing[0], frame.spacing[1], frame.spacing[2]);
    toEye = -normalize(vec3(ray.direction * spacing));
#endif
#if VL3_EFFECTS && VL3_MODE == 1
    marchMaximum(start, delta, count);
#elif VL3_EFFECTS && VL3_MODE == 2
    terminated = marchIso(start, delta, count);
#elif VL3_SKIP_EMPTY
#if VL3_PREINT
    /* The cells were classified by the pre-integrated table for neighbours within the cells
       around (MacroCells' kMaxPreIntegratedStep): a longer step must not skip them. */
    if (max(abs(delta.x), max(abs(delta.y), abs(delta.z))) > float(VL3_CELL_SIZE - 1))
      terminated = march(start, delta, 0, count - 1);
    else
#endif
      terminated = marchSkipping(start, delta, count, skipped, tiles);
#else
    terminated = march(start, delta, 0, count - 1);
#endif
  }
  colour = vec4(sum, 1.0 - transmittance);
  const uint slot = uint(px / 8 + (py / 8) * 4096) % uint(VL3_COUNTER_SLOTS);
  if (taken > 0u) atomicAdd(counters[slot], taken);
  if (terminated) atomicAdd(counters[VL3_COUNTER_SLOTS + int(slot)], 1u);
  if (skipped > 0u) atomicAdd(counters[2 * VL3_COUNTER_SLOTS + int(slot)], skipped);
  if (tiles > 0u) atomicAdd(counters[3 * VL3_COUNTER_SLOTS + int(slot)], tiles);
}
