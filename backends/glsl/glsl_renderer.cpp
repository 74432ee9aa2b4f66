// GLSL renderer: the volume in 3D textures, one fragment-shader ray per pixel into a
// float framebuffer, read back with glReadPixels; OSMesa or EGL underneath.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>

#include "gl_context.hpp"
#include "gl_program.hpp"
#include "gl_target.hpp"
#include "vl3/io.hpp"
#include "vl3/registry.hpp"
#include "vl3/render/backend_support.hpp"
#include "vl3/render/bricks.hpp"
#include "vl3/render/device/layout.hpp"
#include "vl3/render/effects.hpp"
#include "vl3/render/frame_tables.hpp"
#include "vl3/render/macro_cells.hpp"
#include "vl3/render/sampling.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3::glsl {
namespace {

constexpr std::size_t kCounterValues = VL3_COUNTER_KINDS * VL3_COUNTER_SLOTS;
static_assert(VL3_CELL_SIZE == kMacroCellSize, "the shader walks core's macro-cells");
static_assert(VL3_CELL_SIZE - 1 == kMaxPreIntegratedStep,
              "the shader's pre-integrated rays skip cells up to this step");
// The sparse field's storage buffers, in the order uploadSparse makes them.
constexpr GLuint kSparseBindings[] = {VL3_BUFFER_BRICKS, VL3_BUFFER_PAGE_BRICK, VL3_BUFFER_PAGE_VALUE,
                                      VL3_BUFFER_LEVELS};

// How voxels live in a texture: 8- and 16-bit unsigned data normalised (exact), the
// rest as 32-bit float; texel * valueScale is the data value.
struct TextureFormat {
  VoxelType type;
  GLenum internalFormat, format, component;
  float valueScale;
};

TextureFormat textureFormat(VoxelType type) {
  if (type == VoxelType::UInt8) return {type, GL_R8, GL_RED, GL_UNSIGNED_BYTE, 255.0f};
  if (type == VoxelType::UInt16) return {type, GL_R16, GL_RED, GL_UNSIGNED_SHORT, 65535.0f};
  return {VoxelType::Float32, GL_R32F, GL_RED, GL_FLOAT, 1.0f};
}

class GlslRenderer final : public Renderer {
 public:
  explicit GlslRenderer(const BackendOptions& options)
      : context_(makeContext(options.get("gl_context", "auto"))),
        gl_(context_->gl()),
        onLlvmpipe_(context_->description().find("llvmpipe") != std::string::npos),
        programs_(gl_),
        target_(gl_) {
    gl_.GenVertexArrays(1, &vertexArray_);
    gl_.GenBuffers(1, &frame_);
    gl_.GenBuffers(1, &counters_);
    gl_.GenTextures(1, &table_);
    gl_.GenQueries(1, &timer_);
    gl_.GenBuffers(1, &effects_);
    gl_.GenBuffers(1, &preTable_);
  }
  ~GlslRenderer() override {
    try {
      context_->makeCurrent();
    } catch (const Error&) {
      return;  // the context is gone; its objects went with it
    }
    releaseBricks();
    gl_.DeleteQueries(1, &timer_);
    gl_.DeleteTextures(1, &table_);
    gl_.DeleteBuffers(1, &preTable_);
    gl_.DeleteBuffers(1, &effects_);
    gl_.DeleteBuffers(1, &counters_);
    gl_.DeleteBuffers(1, &frame_);
    gl_.DeleteVertexArrays(1, &vertexArray_);
  }

  std::string name() const override { return "glsl"; }
  std::string deviceName() const override { return context_->description(); }
  Capabilities capabilities() const override { return {true, true}; }

  void setVolume(const Block& block, StageTimer& timer) override {
    context_->makeCurrent();
    auto scope = timer.measure(stage::upload);
    block_ = block;
    releaseBricks();
    tables_.newVolume();
    gradients_.newVolume();
    format_ = textureFormat(block.data.type());
    if (block_.data.sparse()) {
      uploadSparse();
      return;
    }
    plan_.emplace(block_, voxelSize(format_.type), limits(), "glsl on " + context_->description());
    gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    for (std::size_t i = 0; i < plan_->bricks().size(); ++i) {
      const Volume voxels = convertVoxels(plan_->voxels(block_, static_cast<int>(i)), format_.type);
      cells_.emplace_back(voxels);
      GLuint texture = 0;
      gl_.GenTextures(1, &texture);
      textures_.push_back(texture);
      gl_.BindTexture(GL_TEXTURE_3D, texture);
      const Index3& n = voxels.dims();
      gl_.TexImage3D(GL_TEXTURE_3D, 0, static_cast<GLint>(format_.internalFormat), static_cast<GLsizei>(n.x),
                     static_cast<GLsizei>(n.y), static_cast<GLsizei>(n.z), 0, format_.format, format_.component,
                     voxels.bytes());
      gl_.check("uploading a " + std::to_string(n.x) + " x " + std::to_string(n.y) + " x " + std::to_string(n.z) +
                " 3D texture");
      for (const GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
        gl_.TexParameteri(GL_TEXTURE_3D, wrap, GL_CLAMP_TO_EDGE);
      gl_.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
      gl_.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    }
    gl_.Finish();
  }

  void render(const Camera& camera, const RenderParams& params, Image& image, StageTimer& timer) override {
    context_->makeCurrent();
    const int side = maxTargetSide(gl_);
    if (image.width() > side || image.height() > side)
      fail("glsl", "a " + std::to_string(image.width()) + " x " + std::to_string(image.height()) +
                       " image exceeds this context's largest render target, " + std::to_string(side) +
                       " pixels a side (" + context_->description() + ")");
    const double dt = worldStep(block_.global, params.stepVoxels);
    refuseRaysLlvmpipeWouldCut(dt);
    const TransferFunction& tf = *params.transferFunction;
    const double unit = tf.unitDistanceOr(block_.global.minSpacing());
    const Effects* effects = activeEffects(params);
    if (effects && effects->mode == RayMode::MaximumIntensity && brickList().size() > 1)
      fail("glsl", "maximum-intensity projection needs the block in one brick on " + context_->description() +
                       "; it takes " + std::to_string(brickList().size()));
    const SampleTable& table = prepareTable(tf, dt, unit, effects, timer);
    zeroCounters(timer);
    const GradientVolume* gradients = prepareGradients(effects, timer);
    uploadEffects(effects, tf, dt, unit, gradients, timer);
    const GLuint program = programFor(params, timer);
    draw(program, camera, params, table, dt, image, timer);
    readBack(image, timer);
    // Outside the footprint the output kept its zeros: compositors send only the footprint.
    image.setActive(blockFootprint(block_, camera, image.width(), image.height()));
  }

 private:
  // llvmpipe stops any shader after 65,535 loop iterations, so a ray with more samples
  // would end early and silently lose opacity (found by the stability suite at 1e-4 voxel
  // steps). Refused instead, from the longest ray through this block.
  void refuseRaysLlvmpipeWouldCut(double dt) const {
    if (!onLlvmpipe_) return;
    const glm::dvec3 extent = glm::dvec3(block_.data.dims() - Index3(1)) * block_.data.geometry().spacing;
    const double samples = glm::length(extent) / dt + 2.0;
    constexpr double kLlvmpipeLoopLimit = 65535.0;
    if (samples > kLlvmpipeLoopLimit)
      fail("glsl", "a ray through this block can take " + std::to_string(static_cast<long long>(samples)) +
                       " samples at this step, more than the 65,535 loop iterations llvmpipe runs in one shader (" +
                       context_->description() + "); use a larger --step, more blocks, or another backend");
  }

  // A sparse field: bricks, page tables and levels in storage buffers, one draw over the
  // block's owned box in global index space.
  void uploadSparse() {
    const SparseField& field = *block_.data.sparse();
    GLint64 largest = 0;
    gl_.GetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &largest);
    const std::size_t brickBytes = field.bricks().size() * sizeof(float);
    if (brickBytes > static_cast<std::size_t>(largest))
      fail("glsl", "the sparse field's " + std::to_string(field.brickCount()) + " bricks need " +
                       std::to_string(brickBytes) + " bytes, more than the " + std::to_string(largest) +
                       "-byte largest storage buffer of " + context_->description() + "; use more blocks or ranks");
    const device::Vl3Levels levels = device::deviceLevels(field, "glsl");
    sparseBuffers_.resize(4);
    gl_.GenBuffers(4, sparseBuffers_.data());
    auto upload = [&](int i, const void* data, std::size_t bytes) {
      gl_.BindBuffer(GL_SHADER_STORAGE_BUFFER, sparseBuffers_[static_cast<std::size_t>(i)]);
      const std::vector<unsigned char> placeholder(4, 0);  // GL takes no empty buffer
      gl_.BufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(std::max<std::size_t>(bytes, 4)),
                     bytes ? data : placeholder.data(), GL_STATIC_DRAW);
    };
    upload(0, field.bricks().data(), brickBytes);
    upload(1, field.pageBrick().data(), field.pageBrick().size() * sizeof(GLint));
    upload(2, field.pageValue().data(), field.pageValue().size() * sizeof(float));
    uploadStorageBlock(gl_, sparseBuffers_[3], &levels, sizeof levels, GL_STATIC_DRAW);
    gl_.check("uploading a sparse field of " + std::to_string(field.byteSize()) + " bytes");
    cells_.emplace_back(block_.data);
    Brick whole;
    whole.dataLo = block_.fieldOrigin();
    whole.dims = field.geometry().dims;
    whole.box = block_.extent.ownedBox();
    sparseBricks_ = {whole};
    gl_.Finish();
  }

  const std::vector<Brick>& brickList() const { return plan_ ? plan_->bricks() : sparseBricks_; }

  BrickLimits limits() const {
    GLint side = 0;
    gl_.GetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &side);
    const auto maxSide = static_cast<std::int64_t>(std::min<std::uint64_t>(
        positiveEnvironmentValue("VL3_GL_MAX_TEXTURE_SIDE", side), static_cast<std::uint64_t>(side)));
    // GL reports no memory size; llvmpipe's textures live in host memory (unknown: no limit).
    const std::uint64_t host = hostMemoryBytes();
    const std::uint64_t memory =
        positiveEnvironmentValue("VL3_GL_MEMORY_BYTES", host > 0 ? host : std::numeric_limits<std::uint64_t>::max());
    // GL has no query for the largest texture in bytes; llvmpipe refuses any over 1 GiB
    // (GL_OUT_OF_MEMORY), so there bricks stay under that.
    const std::uint64_t largest = onLlvmpipe_ ? std::uint64_t{1} << 30 : std::numeric_limits<std::uint64_t>::max();
    return BrickLimits{largest, memory, {maxSide, maxSide, maxSide}};
  }

  void releaseBricks() {
    if (!textures_.empty()) gl_.DeleteTextures(static_cast<GLsizei>(textures_.size()), textures_.data());
    if (!cellTextures_.empty()) gl_.DeleteTextures(static_cast<GLsizei>(cellTextures_.size()), cellTextures_.data());
    if (!sparseBuffers_.empty()) gl_.DeleteBuffers(static_cast<GLsizei>(sparseBuffers_.size()), sparseBuffers_.data());
    if (!gradientTextures_.empty())
      gl_.DeleteTextures(static_cast<GLsizei>(gradientTextures_.size()), gradientTextures_.data());
    textures_.clear();
    gradientTextures_.clear();
    cellTextures_.clear();
    sparseBuffers_.clear();
    cells_.clear();
    plan_.reset();
    tables_.forget();  // the next cells' flags are classified and uploaded anew
  }

  // The frame's table, and in textures the table and which cells it hides (part of T_LoadGPU):
  // built and uploaded again only when the transfer function, step or ray mode change.
  const SampleTable& prepareTable(const TransferFunction& tf, double dt, double unit, const Effects* effects,
                                  StageTimer& timer) {
    auto scope = timer.measure(stage::upload);
    // Pre-integrated frames classify the cells by that table (MacroCells::classifyPreIntegrated).
    const bool preIntegratedCells = effects && effects->preIntegrated && !block_.data.sparse();
    const SampleTable& table = tables_.prepare(tf, dt, unit, effects, timer, [&](const SampleTable& built) {
      uploadTable(built);
      uploadEmptyCells(built, preIntegratedCells ? cachedPreIntegratedTable(tf, dt, unit).get() : nullptr);
    });
    timer.count("macrocells_empty", static_cast<double>(emptyCells_));
    return table;
  }

  // Which macro-cells this table (or the pre-integrated one) hides, classified on the host, a
  // byte per cell as an R8UI 3D texture per brick; nothing when none is hidden.
  void uploadEmptyCells(const SampleTable& table, const PreIntegratedTable* preIntegrated) {
    emptyCells_ = 0;
    for (auto& cells : cells_) {
      if (preIntegrated)
        cells.classifyPreIntegrated(*preIntegrated);
      else
        cells.classify(table);
      emptyCells_ += cells.emptyCount();
    }
    if (emptyCells_ == 0) return;
    growTexturePool(gl_, cellTextures_, cells_.size());
    gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    for (std::size_t i = 0; i < cells_.size(); ++i) {
      const Index3& grid = cells_[i].grid();
      gl_.BindTexture(GL_TEXTURE_3D, cellTextures_[i]);
      gl_.TexImage3D(GL_TEXTURE_3D, 0, GL_R8UI, static_cast<GLsizei>(grid.x), static_cast<GLsizei>(grid.y),
                     static_cast<GLsizei>(grid.z), 0, GL_RED_INTEGER, GL_UNSIGNED_BYTE, cells_[i].emptyFlags().data());
      gl_.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
      gl_.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    }
    gl_.check("uploading the empty macro-cells");
    gl_.Finish();
  }

  void uploadTable(const SampleTable& table) {
    gl_.BindTexture(GL_TEXTURE_1D, table_);
    gl_.TexImage1D(GL_TEXTURE_1D, 0, GL_RGBA32F, static_cast<GLsizei>(table.entries.size()), 0, GL_RGBA, GL_FLOAT,
                   table.entries.data());
    gl_.TexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl_.TexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    gl_.check("uploading the transfer function");
  }

  // Zeroed counters for this frame: part of T_LoadGPU.
  void zeroCounters(StageTimer& timer) {
    auto scope = timer.measure(stage::upload);
    const std::vector<GLuint> zeros(kCounterValues, 0u);
    gl_.BindBuffer(GL_SHADER_STORAGE_BUFFER, counters_);
    gl_.BufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(zeros.size() * sizeof(GLuint)), zeros.data(),
                   GL_DYNAMIC_READ);
    gl_.check("zeroing the counters");
    gl_.Finish();
  }

  // The gradient method of a shaded frame (auto: precomputed when a quarter of the memory
  // limits() counts holds the gradient volume), and the bricks' precomputed gradients as
  // RGBA16I textures, uploaded once per volume: part of T_LoadGPU.
  const GradientVolume* prepareGradients(const Effects* effects, StageTimer& timer) {
    auto scope = timer.measure(stage::upload);
    gradient_ = GradientMethod::Central;
    if (!effects || !effects->needsGradient()) return nullptr;
    gradient_ = chooseGradient(effects->shading.gradient, block_.data, limits().deviceMemory / 4);
    const GradientVolume* volume =
        gradients_.prepare(gradient_, block_.data, block_.extent.dataLo, block_.global, timer);
    if (!volume || !gradientTextures_.empty()) return volume;
    gradientTextures_.resize(brickList().size());
    gl_.GenTextures(static_cast<GLsizei>(gradientTextures_.size()), gradientTextures_.data());
    gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    for (std::size_t i = 0; i < gradientTextures_.size(); ++i) {
      const Brick& brick = brickList()[i];
      const GradientVolume part = volume->subBox(brick.dataLo, brick.dims);
      gl_.BindTexture(GL_TEXTURE_3D, gradientTextures_[i]);
      gl_.TexImage3D(GL_TEXTURE_3D, 0, GL_RGBA16I, static_cast<GLsizei>(brick.dims.x),
                     static_cast<GLsizei>(brick.dims.y), static_cast<GLsizei>(brick.dims.z), 0, GL_RGBA_INTEGER,
                     GL_SHORT, part.components.data());
      gl_.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
      gl_.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    }
    gl_.check("uploading the precomputed gradients");
    gl_.Finish();
    return volume;
  }

  // The effects' constants and pre-integrated table: part of T_LoadGPU.
  void uploadEffects(const Effects* effects, const TransferFunction& tf, double dt, double unit,
                     const GradientVolume* gradients, StageTimer& timer) {
    auto scope = timer.measure(stage::upload);
    const DeviceEffectsData data = deviceEffectsData(effects, block_.global, tf, dt, unit, "glsl", gradients);
    const device::Vl3Effects& fx = data.constants;
    const std::vector<glm::vec4>& preTable = data.preIntegratedEntries();
    uploadStorageBlock(gl_, effects_, &fx, sizeof fx, GL_STATIC_DRAW);
    // The pre-integrated table only when it is another one (the cache hands the same table
    // back while the transfer function and step hold).
    if (!preTableUploaded_ || data.table != uploadedPreTable_) {
      gl_.BindBuffer(GL_SHADER_STORAGE_BUFFER, preTable_);
      gl_.BufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(preTable.size() * sizeof(glm::vec4)),
                     preTable.data(), GL_STATIC_DRAW);
      uploadedPreTable_ = data.table;
      preTableUploaded_ = true;
    }
    gl_.check("uploading the effects");
  }

  // The shader variant for this scene's features, from the #define prelude (cached).
  GLuint programFor(const RenderParams& params, StageTimer& timer) {
    std::string defines =
        "#define VL3_FILTERED " + std::string(params.interpolation == Interpolation::Filtered ? "1" : "0") + "\n";
    defines += "#define VL3_NEAREST " + std::string(params.interpolation == Interpolation::Nearest ? "1" : "0") + "\n";
    defines += "#define VL3_VOXEL_IS_FLOAT " + std::string(isFloatType(block_.data.type()) ? "1" : "0") + "\n";
    const Effects* effects = activeEffects(params);
    // Pre-integrated cells were classified by its own table (prepareTable).
    const bool skipEmpty = emptyCells_ > 0 && (!effects || effects->skipsHiddenCells() ||
                                               (effects->preIntegrated && !block_.data.sparse()));
    defines += "#define VL3_SKIP_EMPTY " + std::string(skipEmpty ? "1" : "0") + "\n";
    defines += "#define VL3_SPARSE " + std::string(block_.data.sparse() ? "1" : "0") + "\n";
    // Every name is defined, 0 when off: GLSL's preprocessor rejects undefined names in #if.
    for (const auto& [name, value] : effectDefines(effects, gradient_))
      defines += "#define " + name + " " + std::to_string(value) + "\n";
    if (const char* extra = std::getenv("VL3_GL_DEFINES")) defines += std::string(extra) + "\n";
    const auto start = std::chrono::steady_clock::now();
    bool built = false;
    const GLuint program =
        programs_.program({{"fullscreen.vert", embedded::fullscreen_vert}},
                          {{"layout.h", embedded::layout_h}, {"raycast.frag", embedded::raycast_frag}}, defines, built);
    timer.count("shader_builds", built ? 1.0 : 0.0);
    timer.count("shader_build_s",
                built ? std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() : 0.0);
    return program;
  }

  static bool isFloatType(VoxelType type) { return type == VoxelType::Float32 || type == VoxelType::Float64; }

  device::Vl3GlFrame frameFor(const Camera& camera, const RayBasis& basis, const RenderParams& params,
                              const SampleTable& table, double dt, const Image& image, const Brick& brick,
                              const MacroCells& cells) const {
    device::Vl3GlFrame f{};
    device::fillRaySetup(f, camera, basis, block_.global, dt, brick);
    device::fillFrame(f, camera, params, table, image.width(), image.height(), format_.valueScale);
    device::fillBrick(f, brick, cells.grid());
    return f;
  }

  // Stage render (T_GPURender): one draw per brick, front to back, blended under, then
  // glFinish; GL_TIME_ELAPSED gives the device's own duration.
  void draw(GLuint program, const Camera& camera, const RenderParams& params, const SampleTable& table, double dt,
            const Image& image, StageTimer& timer) {
    auto scope = timer.measure(stage::render);
    target_.bindCleared(image.width(), image.height());
    gl_.UseProgram(program);
    gl_.BindVertexArray(vertexArray_);
    gl_.ActiveTexture(GL_TEXTURE0 + VL3_UNIT_TABLE);
    gl_.BindTexture(GL_TEXTURE_1D, table_);
    gl_.BindBufferBase(GL_SHADER_STORAGE_BUFFER, VL3_BUFFER_COUNTERS, counters_);
    gl_.BindBufferBase(GL_SHADER_STORAGE_BUFFER, VL3_BUFFER_EFFECTS, effects_);
    gl_.BindBufferBase(GL_SHADER_STORAGE_BUFFER, VL3_BUFFER_PRE_TABLE, preTable_);
    const RayBasis basis = RayGenerator(camera, image.width(), image.height()).basis();
    // Fragments only in the block's footprint (rows are image rows: read back unflipped);
    // the rest keep the clear's zeros.
    const PixelRect footprint = blockFootprint(block_, camera, image.width(), image.height());
    gl_.Enable(GL_SCISSOR_TEST);
    gl_.Scissor(footprint.x0, footprint.y0, footprint.x1 - footprint.x0, footprint.y1 - footprint.y0);
    gl_.BeginQuery(GL_TIME_ELAPSED, timer_);
    for (std::size_t i = 0; i < sparseBuffers_.size(); ++i)
      gl_.BindBufferBase(GL_SHADER_STORAGE_BUFFER, kSparseBindings[i], sparseBuffers_[i]);
    for (const int i : plan_ ? plan_->order(camera) : std::vector<int>{0}) {
      const auto brick = static_cast<std::size_t>(i);
      const device::Vl3GlFrame frame =
          frameFor(camera, basis, params, table, dt, image, brickList()[brick], cells_[brick]);
      uploadStorageBlock(gl_, frame_, &frame, sizeof frame, GL_STREAM_DRAW);
      gl_.BindBufferBase(GL_SHADER_STORAGE_BUFFER, VL3_BUFFER_FRAME, frame_);
      if (emptyCells_ > 0) {
        gl_.ActiveTexture(GL_TEXTURE0 + VL3_UNIT_EMPTY_CELLS);
        gl_.BindTexture(GL_TEXTURE_3D, cellTextures_[brick]);
      }
      if (gradient_ == GradientMethod::Precomputed) {
        gl_.ActiveTexture(GL_TEXTURE0 + VL3_UNIT_GRADIENTS);
        gl_.BindTexture(GL_TEXTURE_3D, gradientTextures_[brick]);
      }
      gl_.ActiveTexture(GL_TEXTURE0 + VL3_UNIT_VOLUME);
      if (!textures_.empty()) gl_.BindTexture(GL_TEXTURE_3D, textures_[brick]);
      gl_.DrawArrays(GL_TRIANGLES, 0, 3);
    }
    gl_.EndQuery(GL_TIME_ELAPSED);
    gl_.Disable(GL_SCISSOR_TEST);
    gl_.Finish();
    gl_.check("ray casting");
    GLuint64 nanoseconds = 0;
    gl_.GetQueryObjectui64v(timer_, GL_QUERY_RESULT, &nanoseconds);
    timer.count("device_render_s", static_cast<double>(nanoseconds) * 1e-9);
    timer.count("bricks", static_cast<double>(brickList().size()));
    timer.count("rays", static_cast<double>(image.pixelCount()));
  }

  // Stage readback (T_ReadBackGPU): the float image and the counters.
  void readBack(Image& image, StageTimer& timer) {
    auto scope = timer.measure(stage::readback);
    target_.readInto(image);
    std::vector<GLuint> counts(kCounterValues, 0u);
    gl_.BindBuffer(GL_SHADER_STORAGE_BUFFER, counters_);
    gl_.GetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(counts.size() * sizeof(GLuint)),
                         counts.data());
    gl_.Finish();
    countDeviceCounters(timer, counts, VL3_COUNTER_SLOTS, !cells_.empty() && cells_.front().marksTiles());
  }

  std::unique_ptr<GlContext> context_;
  const GlApi& gl_;
  const bool onLlvmpipe_;  // its loop and texture-size limits apply
  ProgramCache programs_;
  FloatTarget target_;
  GLuint vertexArray_ = 0, frame_ = 0, counters_ = 0, table_ = 0, timer_ = 0;
  GLuint effects_ = 0, preTable_ = 0;  // storage buffers of Vl3Effects and the pre-integrated table
  Block block_;
  TextureFormat format_{VoxelType::UInt8, GL_R8, GL_RED, GL_UNSIGNED_BYTE, 255.0f};
  std::optional<BrickPlan> plan_;
  std::vector<GLuint> textures_;
  std::vector<MacroCells> cells_;                      // per brick
  std::vector<GLuint> cellTextures_;                   // their empty flags, per brick
  std::vector<Brick> sparseBricks_;                    // sparse fields: one brick over the block, global index space
  std::vector<GLuint> sparseBuffers_;                  // bricks, page tables, levels (kSparseBindings)
  std::int64_t emptyCells_ = 0;                        // over all bricks, for the current table
  FrameTables tables_{true};                           // the table and the cells' flags as last uploaded
  GradientVolumes gradients_;                          // the block's precomputed gradients...
  std::vector<GLuint> gradientTextures_;               // ...and their parts per brick (none until a frame takes them)
  GradientMethod gradient_ = GradientMethod::Central;  // this frame's
  std::shared_ptr<const PreIntegratedTable> uploadedPreTable_;  // what preTable_ holds (null: the placeholder)
  bool preTableUploaded_ = false;
};

// For --list-backends: what each compiled provider gives here.
std::vector<std::string> glslContexts() {
  std::vector<std::string> lines;
  for (const char* provider : {"egl", "osmesa"}) {
    try {
      lines.push_back(makeContext(provider)->description());
    } catch (const Error& e) {
      lines.push_back(std::string(provider) + ": unavailable (" + e.what() + ")");
    }
  }
  return lines;
}

}  // namespace
}  // namespace vl3::glsl

namespace vl3 {

void registerGlslBackend(BackendRegistry& registry) {
  BackendRegistry::Entry entry;
  entry.name = "glsl";
  entry.priority = 4;  // below tbb and opencl: on CPUs it runs on llvmpipe
  entry.summary = std::string("GLSL fragment-shader ray caster on OpenGL 4.5 (") + glsl::compiledProviders() +
                  "): exact or filtered sampling, bricking";
  // Available when a context comes up; the reason names every provider tried.
  entry.available = probeOnce([] { glsl::makeContext("auto"); });
  entry.details = glsl::glslContexts;
  entry.factory = [](const BackendOptions& options) -> std::unique_ptr<Renderer> {
    return std::make_unique<glsl::GlslRenderer>(options);
  };
  registry.add(std::move(entry));
}

}  // namespace vl3
