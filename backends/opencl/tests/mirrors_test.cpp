// The kernel's copies of render's rules, checked against the C++ originals on the same inputs
// (render/include/vl3/render/device/MIRRORS.md): the shared layouts field by field, ownedSpan
// on random rays and blocks, the cell walk, Blinn-Phong and the jitter hash; and compiler
// messages that name raycast.cl's own lines.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "../cl_runtime.hpp"
#include "mirror_cases.hpp"
#include "test_support.hpp"
#include "vl3/io.hpp"
#include "vl3/render/device/layout.hpp"
#include "vl3/render/effects.hpp"

namespace vl3::opencl {
namespace embedded {
extern const char* const raycast_cl;
}
namespace {

// Kernels appended to raycast.cl that call its functions on the host's cases.
constexpr const char* kMirrorKernels = R"CL(
#define VL3_OFFSET(type, name) out[n++] = (int)((__global const char*)&p->name - (__global const char*)p);
#define VL3_OFFSET_ARRAY(type, name, count) VL3_OFFSET(type, name)
#define VL3_OFFSET_ARRAY2(type, name, count, inner) VL3_OFFSET(type, name)

__kernel void vl3_test_offsets(__global const Vl3RaySetup* setup, __global const Vl3Frame* frame,
                               __global const Vl3Levels* levels, __global const Vl3Effects* effects,
                               __global int* out) {
  int n = 0;
  {
    __global const Vl3RaySetup* p = setup;
    VL3_RAY_SETUP_FIELDS(VL3_OFFSET, VL3_OFFSET_ARRAY, real)
    out[n++] = (int)sizeof(*p);
  }
  {
    __global const Vl3Frame* p = frame;
    VL3_FRAME_FIELDS(VL3_OFFSET, VL3_OFFSET_ARRAY)
    out[n++] = (int)sizeof(*p);
  }
  {
    __global const Vl3Levels* p = levels;
    VL3_LEVELS_FIELDS(VL3_OFFSET, VL3_OFFSET_ARRAY, VL3_OFFSET_ARRAY2)
    out[n++] = (int)sizeof(*p);
  }
  {
    __global const Vl3Effects* p = effects;
    VL3_EFFECTS_FIELDS(VL3_OFFSET, VL3_OFFSET_ARRAY, VL3_OFFSET_ARRAY2)
    out[n++] = (int)sizeof(*p);
  }
}

__kernel void vl3_test_rays(const Vl3RaySetup setup, const Vl3Frame frame, const int seed, __global long2* spans,
                            __global double* jitter) {
  const int px = (int)get_global_id(0), py = (int)get_global_id(1);
  if (px >= frame.width || py >= frame.height) return;
  const int i = py * frame.width + px;
  const LatticeRay ray = latticeRay(&setup, px, py, &frame);
  spans[i] = ownedSpan(&ray, &setup, &frame);
  jitter[i] = (double)jitterFraction(seed, px, py);
}

__kernel void vl3_test_walks(__global const float* starts, __global const float* deltas, __global const int* counts,
                             __global const int* grids, const int steps, __global int* out) {
  const int i = (int)get_global_id(0);
  Vl3Frame frame;
  for (int a = 0; a < 3; ++a) frame.cellGrid[a] = grids[3 * i + a];
  const float3 start = (float3)(starts[3 * i], starts[3 * i + 1], starts[3 * i + 2]);
  const float3 delta = (float3)(deltas[3 * i], deltas[3 * i + 1], deltas[3 * i + 2]);
  CellWalk w = startWalk(&frame, start, delta, counts[i]);
  for (int k = 0; k < steps; ++k) {
    __global int* o = out + 2 * (i * steps + k);
    o[0] = w.cell[0] + frame.cellGrid[0] * (w.cell[1] + frame.cellGrid[1] * w.cell[2]);
    o[1] = max(cellLastSample(&w), -1);
    advanceWalk(&w, &frame);
  }
}

__kernel void vl3_test_shade(__global const Vl3Effects* fx, __global const float* cases, __global float* out) {
  const int i = (int)get_global_id(0);
  __global const float* c = cases + 10 * i;
  const float3 lit = shadeGradient(fx, (float3)(c[7], c[8], c[9]), (float3)(c[0], c[1], c[2]), c[3],
                                   (float3)(c[4], c[5], c[6]));
  out[3 * i] = lit.x;
  out[3 * i + 1] = lit.y;
  out[3 * i + 2] = lit.z;
}

/* Eight cases a work-item, lit in lanes as the eight-sample march lights them (one eye). */
__kernel void vl3_test_shade8(__global const Vl3Effects* fx, __global const float* cases, __global float* out) {
  const int first = 8 * (int)get_global_id(0);
  __global const float* c = cases + 10 * first;
  const AimedLights aimed = aimLights(fx, (float3)(c[7], c[8], c[9]));
  float g[3][8];
  for (int k = 0; k < 8; ++k)
    for (int a = 0; a < 3; ++a) g[a][k] = c[10 * k + 4 + a];
  float8 scale, add;
  int lit[8];
  float scales[8], adds[8];
  vstore8(light8(fx, &aimed, vload8(0, g[0]), vload8(0, g[1]), vload8(0, g[2]), &scale, &add), 0, lit);
  vstore8(scale, 0, scales);
  vstore8(add, 0, adds);
  for (int k = 0; k < 8; ++k) {
    __global const float* own = c + 10 * k;
    const float3 rgb = (float3)(own[0], own[1], own[2]);
    const float3 colour = lit[k] && own[3] > 0.0f ? litColour(fx, rgb, own[3], scales[k], adds[k]) : rgb;
    out[3 * (first + k)] = colour.x;
    out[3 * (first + k) + 1] = colour.y;
    out[3 * (first + k) + 2] = colour.z;
  }
}
)CL";

std::size_t roundUp(int pixels) { return static_cast<std::size_t>((pixels + 7) / 8 * 8); }

// The variant the mirrors are built in: double ray setup, the cell walk and shading on.
std::string mirrorOptions(bool fp64) {
  std::string options = "-DVL3_VOXEL=float -DVL3_VOXEL_IS_FLOAT=1 -DVL3_FILTERED=0 -DVL3_NEAREST=0";
  options += " -DVL3_ACCUMULATE=0 -DVL3_INDEX=int -DVL3_LANES=1 -DVL3_SKIP_EMPTY=1 -DVL3_SPARSE=0";
  options += " -DVL3_EFFECTS=1 -DVL3_MODE=0 -DVL3_SHADE=1 -DVL3_CLIP=1 -DVL3_JITTER=1 -DVL3_PREINT=0";
  return options + (fp64 ? " -DVL3_FP64=1" : " -DVL3_FP64=0");
}

class OpenclMirrors : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::requireBackend("opencl")) GTEST_SKIP() << "opencl unavailable";
    device_ = &selectDevice(BackendOptions{});
    if (!device_->fp64) GTEST_SKIP() << "the mirrors compare double ray setup; " << device_->label() << " has no fp64";
    context_ = &contextFor(*device_);
    queue_ = context_->makeQueue();
  }

  cl::Program build(bool fp64) const {
    return buildProgram(context_->context(), *device_, kernelSources({{"mirrors.cl", kMirrorKernels}}),
                        mirrorOptions(fp64));
  }
  template <class T>
  cl::Buffer input(const std::vector<T>& values) const {
    return cl::Buffer(context_->context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, values.size() * sizeof(T),
                      const_cast<T*>(values.data()));
  }
  template <class T>
  cl::Buffer input(const T& value) const {
    return cl::Buffer(context_->context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof(T), const_cast<T*>(&value));
  }
  cl::Buffer output(std::size_t bytes) const { return cl::Buffer(context_->context(), CL_MEM_WRITE_ONLY, bytes); }
  template <class T>
  std::vector<T> read(const cl::Buffer& buffer, std::size_t count) {
    std::vector<T> values(count);
    queue_.enqueueReadBuffer(buffer, CL_TRUE, 0, count * sizeof(T), values.data());
    return values;
  }
  // Runs a shading mirror kernel, `casesPerItem` cases a work-item, against the C++ original.
  void expectShadedAsTheOriginal(const char* name, const std::vector<test::ShadeCase>& cases,
                                 std::size_t casesPerItem) {
    const test::ShadeScene scene;
    const device::Vl3Effects fx = scene.constants("opencl");
    cl::Kernel kernel(build(true), name);
    const cl::Buffer out = output(cases.size() * 3 * sizeof(float));
    const cl::Buffer fxBuffer = input(fx), caseBuffer = input(test::packShadeCases(cases));
    kernel.setArg(0, fxBuffer);
    kernel.setArg(1, caseBuffer);
    kernel.setArg(2, out);
    const std::size_t items = cases.size() / casesPerItem;
    run(kernel, cl::NDRange(items), cl::NDRange(items % 50 == 0 ? 50 : 1));
    const std::vector<float> lit = read<float>(out, cases.size() * 3);
    test::expectShadedAsTheOriginal(scene, cases, std::vector<double>(lit.begin(), lit.end()));
  }
  // Fixed work-group sizes: PoCL compiles a kernel anew for each one it is given.
  void run(cl::Kernel& kernel, const cl::NDRange& global, const cl::NDRange& local) {
    queue_.enqueueNDRangeKernel(kernel, cl::NullRange, global, local);
    queue_.finish();
  }

  const DeviceInfo* device_ = nullptr;
  DeviceContext* context_ = nullptr;
  cl::CommandQueue queue_;
};

// Every field's offset, then the struct's size, as the host compiler lays them out.
#define VL3_HOST_OFFSET(type, name) offsets.push_back(static_cast<int>(offsetof(Struct, name)));
#define VL3_HOST_OFFSET_ARRAY(type, name, count) VL3_HOST_OFFSET(type, name)
#define VL3_HOST_OFFSET_ARRAY2(type, name, count, inner) VL3_HOST_OFFSET(type, name)
template <class Real>
std::vector<int> hostOffsets() {
  std::vector<int> offsets;
  {
    using Struct = device::Vl3RaySetup<Real>;
    VL3_RAY_SETUP_FIELDS(VL3_HOST_OFFSET, VL3_HOST_OFFSET_ARRAY, Real)
    offsets.push_back(sizeof(Struct));
  }
  {
    using Struct = device::Vl3Frame;
    VL3_FRAME_FIELDS(VL3_HOST_OFFSET, VL3_HOST_OFFSET_ARRAY)
    offsets.push_back(sizeof(Struct));
  }
  {
    using Struct = device::Vl3Levels;
    VL3_LEVELS_FIELDS(VL3_HOST_OFFSET, VL3_HOST_OFFSET_ARRAY, VL3_HOST_OFFSET_ARRAY2)
    offsets.push_back(sizeof(Struct));
  }
  {
    using Struct = device::Vl3Effects;
    VL3_EFFECTS_FIELDS(VL3_HOST_OFFSET, VL3_HOST_OFFSET_ARRAY, VL3_HOST_OFFSET_ARRAY2)
    offsets.push_back(sizeof(Struct));
  }
  return offsets;
}

TEST_F(OpenclMirrors, TheSharedLayoutsHaveTheHostsOffsetsFieldByField) {
  for (const bool fp64 : {true, false}) {
    const std::vector<int> expected = fp64 ? hostOffsets<cl_double>() : hostOffsets<cl_float>();
    cl::Kernel kernel(build(fp64), "vl3_test_offsets");
    const cl::Buffer setup = output(sizeof(device::Vl3RaySetup<cl_double>)), frame = output(sizeof(device::Vl3Frame));
    const cl::Buffer levels = output(sizeof(device::Vl3Levels)), effects = output(sizeof(device::Vl3Effects));
    const cl::Buffer out = output(expected.size() * sizeof(int));
    kernel.setArg(0, setup);
    kernel.setArg(1, frame);
    kernel.setArg(2, levels);
    kernel.setArg(3, effects);
    kernel.setArg(4, out);
    run(kernel, cl::NDRange(1), cl::NDRange(1));
    EXPECT_EQ(read<int>(out, expected.size()), expected) << (fp64 ? "double" : "float") << " ray setup";
  }
}

TEST_F(OpenclMirrors, OwnedSpansAndJitterEqualTheCppOriginalsOnRandomRays) {
  cl::Kernel kernel(build(true), "vl3_test_rays");
  std::size_t rays = 0, owned = 0;
  for (const test::RayCase& c : test::randomRayCases(60, 2718)) {
    device::Vl3RaySetup<cl_double> setup{};
    device::Vl3Frame frame{};
    test::fillDeviceCase(c, setup, frame);
    const std::size_t pixels = static_cast<std::size_t>(c.width) * static_cast<std::size_t>(c.height);
    const cl::Buffer spans = output(pixels * sizeof(cl_long2)), jitter = output(pixels * sizeof(double));
    const int seed = static_cast<int>(rays % 100000);
    kernel.setArg(0, setup);
    kernel.setArg(1, frame);
    kernel.setArg(2, seed);
    kernel.setArg(3, spans);
    kernel.setArg(4, jitter);
    run(kernel, cl::NDRange(roundUp(c.width), roundUp(c.height)), cl::NDRange(8, 8));
    std::vector<std::int64_t> first, last;
    for (const cl_long2& span : read<cl_long2>(spans, pixels)) {
      first.push_back(span.s[0]);
      last.push_back(span.s[1]);
    }
    SCOPED_TRACE("case at ray " + std::to_string(rays));
    owned +=
        test::expectRaysAsTheOriginal(c, static_cast<std::uint32_t>(seed), first, last, read<double>(jitter, pixels));
    rays += pixels;
  }
  EXPECT_GT(rays, 10000u);
  EXPECT_GT(owned, rays / 10) << "most cases must own samples, or the test compares empty spans only";
}

TEST_F(OpenclMirrors, TheCellWalkVisitsTheCppWalksCells) {
  const std::vector<test::WalkCase> walks = test::randomWalkCases(500, 31415);
  const int steps = 40;
  std::vector<float> starts, deltas;
  std::vector<int> counts, grids;
  for (const auto& w : walks) {
    for (int a = 0; a < 3; ++a) {
      starts.push_back(w.start[a]);
      deltas.push_back(w.delta[a]);
      grids.push_back(static_cast<int>(w.grid[a]));
    }
    counts.push_back(w.count);
  }
  cl::Kernel kernel(build(true), "vl3_test_walks");
  const cl::Buffer out = output(walks.size() * steps * 2 * sizeof(int));
  // OpenCL does not keep an argument's buffer alive: each is held here until the kernel ran.
  const cl::Buffer startBuffer = input(starts), deltaBuffer = input(deltas);
  const cl::Buffer countBuffer = input(counts), gridBuffer = input(grids);
  kernel.setArg(0, startBuffer);
  kernel.setArg(1, deltaBuffer);
  kernel.setArg(2, countBuffer);
  kernel.setArg(3, gridBuffer);
  kernel.setArg(4, steps);
  kernel.setArg(5, out);
  run(kernel, cl::NDRange(walks.size()), cl::NDRange(walks.size() % 100 == 0 ? 100 : 1));
  const std::vector<int> got = read<int>(out, walks.size() * steps * 2);
  for (std::size_t i = 0; i < walks.size(); ++i) {
    const std::vector<std::int32_t> expected = test::walkSequence(walks[i], steps);
    const std::vector<int> device(got.begin() + static_cast<std::ptrdiff_t>(i * steps * 2),
                                  got.begin() + static_cast<std::ptrdiff_t>((i + 1) * steps * 2));
    ASSERT_EQ(device, expected) << "walk " << i;
  }
}

TEST_F(OpenclMirrors, BlinnPhongEqualsTheCppShadingWithin1e6) {
  expectShadedAsTheOriginal("vl3_test_shade", test::randomShadeCases(2000, 1618), 1);
}

// The eight-lane lighting of the CPU march (light8, litColour) on the same kind of cases, eight
// to a work-item that share the first one's eye.
TEST_F(OpenclMirrors, BlinnPhongInLanesEqualsTheCppShadingWithin1e6) {
  std::vector<test::ShadeCase> cases = test::randomShadeCases(2000, 2718);
  for (std::size_t i = 0; i < cases.size(); ++i) cases[i].toEye = cases[i / 8 * 8].toEye;
  expectShadedAsTheOriginal("vl3_test_shade8", cases, 8);
}

// The line of raycast.cl where a voxel type that does not exist is first reported: the first
// use of VolumeData after its definition for the exact-trilinear buffers.
int firstVoxelTypeUse() {
  const std::string text = embedded::raycast_cl;
  const std::string definition = "#define VolumeData __global const VL3_VOXEL*";
  const auto use = text.find("VolumeData ", text.find(definition) + definition.size());
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(use), '\n'));
}

TEST_F(OpenclMirrors, CompilerMessagesNameRaycastClsOwnLines) {
  std::string options = mirrorOptions(true) + " -DVL3_VOXEL_IS_FLOAT=0 -DVL3_VOXEL=vl3_no_such_type";
  try {
    buildProgram(context_->context(), *device_, kernelSources(), options);
    FAIL() << "a kernel naming no type must not build";
  } catch (const Error& e) {
    const std::string where = "raycast.cl:" + std::to_string(firstVoxelTypeUse()) + ":";
    EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << "expected " << where << " in\n" << e.what();
  }
}

}  // namespace
}  // namespace vl3::opencl
