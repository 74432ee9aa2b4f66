// The shader's copies of render's rules, checked against the C++ originals on the same inputs
// (render/include/vl3/render/device/MIRRORS.md): the shared blocks' offsets as the driver lays
// them out, ownedSpan on random rays and blocks, the cell walk, Blinn-Phong, the jitter hash.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "gl_context.hpp"
#include "gl_program.hpp"
#include "gl_target.hpp"
#include "mirror_cases.hpp"
#include "test_support.hpp"
#include "vl3/render/device/layout.hpp"
#include "vl3/render/effects.hpp"

namespace vl3::glsl {
namespace {

// raycast.frag's main is renamed by a source placed before it, so this file's main runs
// instead, on one case per fragment; VL3_MIRROR picks the test.
constexpr const char* kRenameMain = "#define main vl3_raycast_main\n";
constexpr const char* kMirrorShader = R"GLSL(
#undef main
layout(std430, binding = 8) buffer MirrorInts { int mirrorInts[]; };
layout(std430, binding = 9) buffer MirrorValues { double mirrorValues[]; };
layout(std430, binding = 10) readonly buffer MirrorInput { float mirrorInput[]; };

void main() {
  frame = frameBlock.stored;
  const int px = int(gl_FragCoord.x), py = int(gl_FragCoord.y);
#if VL3_MIRROR == 0
  /* Every block referenced, so the driver lays all three out. */
  if (px == 0) mirrorValues[0] = double(frame.width) + double(levels.count) + double(fx.iso);
#elif VL3_MIRROR == 1
  const int i = py * frame.width + px;
  LatticeRay ray = latticeRay(px, py);
  rayNear = frame.tNear;
  const ivec2 span = ownedSpan(ray);
  mirrorInts[2 * i] = span.x;
  mirrorInts[2 * i + 1] = span.y;
  mirrorValues[i] = jitterFraction(fx.jitterSeed, px, py);
#elif VL3_MIRROR == 2
  /* One walk per draw: start, delta, count in the input. */
  const vec3 start = vec3(mirrorInput[0], mirrorInput[1], mirrorInput[2]);
  const vec3 delta = vec3(mirrorInput[3], mirrorInput[4], mirrorInput[5]);
  const int count = int(mirrorInput[6]), steps = int(mirrorInput[7]);
  startWalk(start, delta);
  for (int k = 0; k < steps; ++k) {
    mirrorInts[2 * k] = cell.x + frame.cellGrid[0] * (cell.y + frame.cellGrid[1] * cell.z);
    mirrorInts[2 * k + 1] = max(cellLastSample(count), -1);
    advanceWalk();
  }
#elif VL3_MIRROR == 3
  const int c = 10 * px;
  toEye = vec3(mirrorInput[c + 7], mirrorInput[c + 8], mirrorInput[c + 9]);
  const vec3 lit = shadeGradient(vec3(mirrorInput[c], mirrorInput[c + 1], mirrorInput[c + 2]), mirrorInput[c + 3],
                                 vec3(mirrorInput[c + 4], mirrorInput[c + 5], mirrorInput[c + 6]));
  for (int a = 0; a < 3; ++a) mirrorValues[3 * px + a] = double(lit[a]);
#endif
}
)GLSL";

constexpr GLuint kInts = 8, kValues = 9, kInput = 10;

class GlslMirrors : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::requireBackend("glsl")) GTEST_SKIP() << "glsl unavailable";
    context_ = makeContext("auto");
    programs_ = std::make_unique<ProgramCache>(gl());
    target_ = std::make_unique<FloatTarget>(gl());
    gl().GenVertexArrays(1, &vertexArray_);
  }
  void TearDown() override {
    if (!context_) return;
    releaseBuffers();
    gl().DeleteVertexArrays(1, &vertexArray_);
    target_.reset();
    programs_.reset();
  }
  const GlApi& gl() const { return context_->gl(); }

  // The ray caster's exact sparse variant with the cell walk, shading and jitter compiled in.
  GLuint program(int mirror) {
    std::string defines = "#define VL3_MIRROR " + std::to_string(mirror) + "\n";
    for (const char* name :
         {"VL3_SKIP_EMPTY", "VL3_SPARSE", "VL3_VOXEL_IS_FLOAT", "VL3_EFFECTS", "VL3_SHADE", "VL3_CLIP", "VL3_JITTER"})
      defines += std::string("#define ") + name + " 1\n";
    for (const char* name : {"VL3_FILTERED", "VL3_NEAREST", "VL3_MODE", "VL3_PREINT"})
      defines += std::string("#define ") + name + " 0\n";
    bool built = false;
    return programs_->program({{"fullscreen.vert", embedded::fullscreen_vert}},
                              {{"layout.h", embedded::layout_h},
                               {"rename main", kRenameMain},
                               {"raycast.frag", embedded::raycast_frag},
                               {"mirrors.frag", kMirrorShader}},
                              defines, built);
  }
  // A storage buffer of `bytes` (from `data` when given) bound at `binding`, kept until
  // releaseBuffers; read() finds a binding's latest buffer.
  void bind(GLuint binding, const void* data, std::size_t bytes) {
    GLuint buffer = 0;
    gl().GenBuffers(1, &buffer);
    buffers_.push_back(buffer);
    bindings_.push_back(binding);
    // Padded as the renderer uploads its blocks; zeros where no data is given.
    const std::vector<unsigned char> zeros(data ? 0 : bytes, 0);
    uploadStorageBlock(gl(), buffer, data ? data : zeros.data(), bytes, GL_DYNAMIC_READ);
    gl().BindBufferBase(GL_SHADER_STORAGE_BUFFER, binding, buffer);
  }
  template <class T>
  std::vector<T> read(GLuint binding, std::size_t count) {
    std::vector<T> values(count);
    gl().BindBuffer(GL_SHADER_STORAGE_BUFFER, buffers_[bindingOrder(binding)]);
    gl().GetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(count * sizeof(T)), values.data());
    return values;
  }
  void draw(GLuint program, int width, int height) {
    target_->bindCleared(width, height);
    gl().Disable(GL_BLEND);
    gl().UseProgram(program);
    gl().BindVertexArray(vertexArray_);
    gl().DrawArrays(GL_TRIANGLES, 0, 3);
    gl().MemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    gl().Finish();
    gl().check("drawing a mirror test");
  }
  void releaseBuffers() {
    if (!buffers_.empty()) gl().DeleteBuffers(static_cast<GLsizei>(buffers_.size()), buffers_.data());
    buffers_.clear();
    bindings_.clear();
  }
  std::size_t bindingOrder(GLuint binding) const {
    for (std::size_t i = bindings_.size(); i-- > 0;)
      if (bindings_[i] == binding) return i;
    ADD_FAILURE() << "no buffer bound at " << binding;
    return 0;
  }

  std::unique_ptr<GlContext> context_;
  std::unique_ptr<ProgramCache> programs_;
  std::unique_ptr<FloatTarget> target_;
  GLuint vertexArray_ = 0;
  std::vector<GLuint> buffers_, bindings_;
};

// Each field's interface name and host offset, then the block's size under its own name.
#define VL3_HOST_FIELD(type, name) fields.push_back({block + "." #name, static_cast<GLint>(offsetof(Struct, name))});
#define VL3_HOST_ARRAY(type, name, count) \
  fields.push_back({block + "." #name "[0]", static_cast<GLint>(offsetof(Struct, name))});
#define VL3_HOST_ARRAY2(type, name, count, inner) \
  fields.push_back({block + "." #name "[0][0]", static_cast<GLint>(offsetof(Struct, name))});
struct Field {
  std::string name;
  GLint offset;
};
std::vector<Field> hostFields() {
  std::vector<Field> fields;
  {
    using Struct = device::Vl3GlFrame;
    const std::string block = "Vl3FrameBlock.stored";
    VL3_RAY_SETUP_FIELDS(VL3_HOST_FIELD, VL3_HOST_ARRAY, double)
    VL3_FRAME_FIELDS(VL3_HOST_FIELD, VL3_HOST_ARRAY)
  }
  {
    using Struct = device::Vl3Levels;
    const std::string block = "Vl3LevelsBlock";
    VL3_LEVELS_FIELDS(VL3_HOST_FIELD, VL3_HOST_ARRAY, VL3_HOST_ARRAY2)
  }
  {
    using Struct = device::Vl3Effects;
    const std::string block = "Vl3EffectsBlock";
    VL3_EFFECTS_FIELDS(VL3_HOST_FIELD, VL3_HOST_ARRAY, VL3_HOST_ARRAY2)
  }
  return fields;
}

TEST_F(GlslMirrors, TheSharedBlocksHaveTheHostsOffsetsFieldByField) {
  const GLuint linked = program(0);
  for (const Field& field : hostFields()) {
    const GLuint index = gl().GetProgramResourceIndex(linked, GL_BUFFER_VARIABLE, field.name.c_str());
    ASSERT_NE(index, GL_INVALID_INDEX) << field.name << " is not in the linked program";
    const GLenum property = GL_OFFSET;
    GLint offset = -1;
    gl().GetProgramResourceiv(linked, GL_BUFFER_VARIABLE, index, 1, &property, 1, nullptr, &offset);
    EXPECT_EQ(offset, field.offset) << field.name;
  }
  const std::pair<const char*, std::size_t> blocks[] = {{"Vl3FrameBlock", sizeof(device::Vl3GlFrame)},
                                                        {"Vl3LevelsBlock", sizeof(device::Vl3Levels)},
                                                        {"Vl3EffectsBlock", sizeof(device::Vl3Effects)}};
  for (const auto& [name, size] : blocks) {
    const GLuint index = gl().GetProgramResourceIndex(linked, GL_SHADER_STORAGE_BLOCK, name);
    ASSERT_NE(index, GL_INVALID_INDEX) << name;
    const GLenum property = GL_BUFFER_DATA_SIZE;
    GLint bytes = -1;
    gl().GetProgramResourceiv(linked, GL_SHADER_STORAGE_BLOCK, index, 1, &property, 1, nullptr, &bytes);
    EXPECT_EQ(static_cast<std::size_t>(bytes), storageBlockBytes(size)) << name << ": the host uploads too few bytes";
  }
}

TEST_F(GlslMirrors, OwnedSpansAndJitterEqualTheCppOriginalsOnRandomRays) {
  const GLuint linked = program(1);
  std::size_t rays = 0, owned = 0;
  for (const test::RayCase& c : test::randomRayCases(60, 2718)) {
    device::Vl3GlFrame frame{};
    test::fillDeviceCase(c, frame, frame);
    device::Vl3Effects fx{};
    fx.jitterSeed = static_cast<int>(rays % 100000);
    const std::size_t pixels = static_cast<std::size_t>(c.width) * static_cast<std::size_t>(c.height);
    bind(VL3_BUFFER_FRAME, &frame, sizeof frame);
    bind(VL3_BUFFER_EFFECTS, &fx, sizeof fx);
    bind(kInts, nullptr, pixels * 2 * sizeof(GLint));
    bind(kValues, nullptr, pixels * sizeof(double));
    draw(linked, c.width, c.height);
    std::vector<std::int64_t> first, last;
    const std::vector<GLint> spans = read<GLint>(kInts, pixels * 2);
    for (std::size_t i = 0; i < pixels; ++i) {
      first.push_back(spans[2 * i]);
      last.push_back(spans[2 * i + 1]);
    }
    SCOPED_TRACE("case at ray " + std::to_string(rays));
    owned += test::expectRaysAsTheOriginal(c, static_cast<std::uint32_t>(fx.jitterSeed), first, last,
                                           read<double>(kValues, pixels));
    rays += pixels;
    releaseBuffers();
  }
  EXPECT_GT(rays, 10000u);
  EXPECT_GT(owned, rays / 10) << "most cases must own samples, or the test compares empty spans only";
}

TEST_F(GlslMirrors, TheCellWalkVisitsTheCppWalksCells) {
  const GLuint linked = program(2);
  const int steps = 40;
  int walked = 0;
  for (const test::WalkCase& w : test::randomWalkCases(200, 31415)) {
    device::Vl3GlFrame frame{};
    for (int a = 0; a < 3; ++a) frame.cellGrid[a] = static_cast<int>(w.grid[a]);
    const std::vector<float> input{w.start.x,
                                   w.start.y,
                                   w.start.z,
                                   w.delta.x,
                                   w.delta.y,
                                   w.delta.z,
                                   static_cast<float>(w.count),
                                   static_cast<float>(steps)};
    bind(VL3_BUFFER_FRAME, &frame, sizeof frame);
    bind(kInput, input.data(), input.size() * sizeof(float));
    bind(kInts, nullptr, 2 * steps * sizeof(GLint));
    draw(linked, 1, 1);
    const std::vector<GLint> got = read<GLint>(kInts, 2 * steps);
    ASSERT_EQ(std::vector<std::int32_t>(got.begin(), got.end()), test::walkSequence(w, steps)) << "walk " << walked;
    ++walked;
    releaseBuffers();
  }
}

TEST_F(GlslMirrors, BlinnPhongEqualsTheCppShadingWithin1e6) {
  const test::ShadeScene scene;
  const device::Vl3Effects fx = scene.constants("glsl");
  const std::vector<test::ShadeCase> cases = test::randomShadeCases(2000, 1618);
  const std::vector<float> packed = test::packShadeCases(cases);
  const GLuint linked = program(3);
  bind(VL3_BUFFER_EFFECTS, &fx, sizeof fx);
  bind(kInput, packed.data(), packed.size() * sizeof(float));
  bind(kValues, nullptr, cases.size() * 3 * sizeof(double));
  draw(linked, static_cast<int>(cases.size()), 1);
  test::expectShadedAsTheOriginal(scene, cases, read<double>(kValues, cases.size() * 3));
}

}  // namespace
}  // namespace vl3::glsl
