// OpenCL renderer: one work-item per pixel on any OpenCL device (PoCL on CPUs),
// exact trilinear from buffers or the device's filtered 3D images, bricked when needed.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cl_runtime.hpp"
#include "vl3/registry.hpp"
#include "vl3/render/backend_support.hpp"
#include "vl3/render/bricks.hpp"
#include "vl3/render/device/layout.hpp"
#include "vl3/render/effects.hpp"
#include "vl3/render/frame_tables.hpp"
#include "vl3/render/macro_cells.hpp"
#include "vl3/render/sampling.hpp"
#include "vl3/sparse_field.hpp"

namespace vl3::opencl {
namespace {

using device::Vl3Frame;
using device::Vl3Levels;
using RaySetup64 = device::Vl3RaySetup<cl_double>;
using RaySetup32 = device::Vl3RaySetup<cl_float>;

constexpr std::size_t kLocalSide = 8;  // work-groups of 8 x 8 pixels
constexpr std::size_t kCounterValues = VL3_COUNTER_KINDS * VL3_COUNTER_SLOTS;
static_assert(VL3_CELL_SIZE == kMacroCellSize, "the kernel walks core's macro-cells");
static_assert(VL3_CELL_SIZE - 1 == kMaxPreIntegratedStep,
              "the kernel's pre-integrated rays skip cells up to this step");

// OpenCL C names of the voxel types, in VoxelType order.
constexpr const char* kClTypeNames[] = {"uchar", "char", "ushort", "short", "uint", "int", "float", "double"};

std::string clTypeName(VoxelType type) { return kClTypeNames[static_cast<std::size_t>(type)]; }

// How the volume lives on the device for one interpolation mode.
struct DeviceFormat {
  VoxelType type;               // the type uploaded (after any conversion)
  cl::ImageFormat imageFormat;  // filtered path only
  float valueScale = 1.0f;      // texel value -> data value (normalised formats)
};

DeviceFormat deviceFormat(VoxelType type, Interpolation interpolation, bool fp64) {
  if (interpolation == Interpolation::Exact)
    return {type == VoxelType::Float64 && !fp64 ? VoxelType::Float32 : type, {}, 1.0f};
  // Normalised formats keep 8- and 16-bit data exact in the texture; the rest as float.
  if (type == VoxelType::UInt8) return {type, cl::ImageFormat(CL_R, CL_UNORM_INT8), 255.0f};
  if (type == VoxelType::UInt16) return {type, cl::ImageFormat(CL_R, CL_UNORM_INT16), 65535.0f};
  return {VoxelType::Float32, cl::ImageFormat(CL_R, CL_FLOAT), 1.0f};
}

// The feature set a kernel variant is compiled for (docs/effects.md).
struct KernelFeatures {
  bool fp64 = false;
  VoxelType voxel = VoxelType::UInt8;
  bool filtered = false;
  bool nearest = false;                               // the nearest lattice point's value (no blending)
  bool accumulate = false;                            // several bricks: continue each pixel's earlier bricks
  bool wideIndex = false;                             // bricks of 2^31 voxels or more need 64-bit offsets
  int lanes = 1;                                      // samples per vector step: 8 on CPU devices (narrow offsets only)
  bool skipEmpty = false;                             // some macro-cell is invisible under this transfer function
  bool sparse = false;                                // a sparse or AMR field: bricks through page tables
  const Effects* effects = nullptr;                   // the scene's effects (null: plain rays)
  GradientMethod gradient = GradientMethod::Central;  // shading's, as chooseGradient gave it
};

std::string kernelOptions(const KernelFeatures& f) {
  auto flag = [](const char* name, bool on) { return std::string(" -D") + name + (on ? "=1" : "=0"); };
  std::string options = "-DVL3_VOXEL=" + clTypeName(f.voxel);
  options += flag("VL3_FP64", f.fp64);
  options += flag("VL3_VOXEL_IS_FLOAT", f.voxel == VoxelType::Float32 || f.voxel == VoxelType::Float64);
  options += flag("VL3_FILTERED", f.filtered);
  options += flag("VL3_NEAREST", f.nearest);
  options += flag("VL3_ACCUMULATE", f.accumulate);
  options += std::string(" -DVL3_INDEX=") + (f.wideIndex ? "long" : "int");
  options += " -DVL3_LANES=" + std::to_string(f.wideIndex ? 1 : f.lanes);
  options += flag("VL3_SKIP_EMPTY", f.skipEmpty);
  options += flag("VL3_SPARSE", f.sparse);
  for (const auto& [name, value] : effectDefines(f.effects, f.gradient))
    options += " -D" + name + "=" + std::to_string(value);
  // Extra options for experiments (say, -cl-mad-enable); they join the cache key.
  if (const char* extra = std::getenv("VL3_CL_BUILD_OPTIONS")) options += std::string(" ") + extra;
  return options;
}

// CPUs gain from explicit vectors of samples; GPUs already run one ray per lane.
int laneCount(const DeviceInfo& device) { return device.type == "CPU" ? 8 : 1; }

template <class Setup>
Setup raySetup(const Camera& camera, const RayBasis& basis, const Geometry& global, double dt, const Brick& brick) {
  Setup s{};
  device::fillRaySetup(s, camera, basis, global, dt, brick);
  return s;
}

class OpenclRenderer final : public Renderer {
 public:
  explicit OpenclRenderer(const BackendOptions& options)
      : device_(selectDevice(options)), context_(contextFor(device_)), queue_(context_.makeQueue()) {}

  std::string name() const override { return "opencl"; }
  std::string deviceName() const override { return device_.label(); }
  Capabilities capabilities() const override { return {device_.limits.images, true}; }

  void setVolume(const Block& block, StageTimer& timer) override {
    block_ = block;
    resident_.reset();
    tables_.newVolume();
    gradients_.newVolume();
    makeResident(Interpolation::Exact, timer);
  }

  // The bricks the kernel runs over: the plan's, or for a sparse field one over the field's
  // window of the lattice (the field's own bricks sit behind its page tables).
  const std::vector<Brick>& brickList() const { return plan_ ? plan_->bricks() : sparseBricks_; }

  void render(const Camera& camera, const RenderParams& params, Image& image, StageTimer& timer) override {
    try {
      // Nearest-point sampling reads the same buffers as exact trilinear.
      makeResident(params.interpolation == Interpolation::Filtered ? Interpolation::Filtered : Interpolation::Exact,
                   timer);
      const double dt = worldStep(block_.global, params.stepVoxels);
      const TransferFunction& tf = *params.transferFunction;
      const double unit = tf.unitDistanceOr(block_.global.minSpacing());
      const Effects* effects = activeEffects(params);
      if (effects && effects->mode == RayMode::MaximumIntensity && brickList().size() > 1)
        fail("opencl", "maximum-intensity projection needs the block in one brick on " + device_.label() +
                           "; it takes " + std::to_string(brickList().size()));
      const SampleTable& table = prepareTable(tf, dt, unit, effects, timer);
      uploadFrameData(image, timer);
      const GradientVolume* gradients = prepareGradients(effects, timer);
      uploadEffects(effects, tf, dt, unit, gradients, timer);
      bool firstLaunch = false;
      cl::Kernel& kernel = kernelFor(params, firstLaunch, timer);
      Vl3Frame frame = frameFor(camera, params, table, image);
      if (firstLaunch) warmUp(kernel, frame, camera, dt, timer);
      castRays(kernel, frame, camera, dt, image, timer);
      readBack(image, timer);
      // Outside the footprint the output kept its zeros: compositors send only the footprint.
      image.setActive(blockFootprint(block_, camera, image.width(), image.height()));
    } catch (const cl::Error& e) {
      rethrowAsError(e, "rendering on " + device_.label());
    }
  }

 private:
  struct ResidentBrick {
    cl::Buffer buffer;      // exact path
    cl::Image3D image;      // filtered path
    cl::Buffer gradients;   // the brick's precomputed gradients (none until a frame takes them)
    MacroCells cells;       // value ranges of the brick's 8^3 cells, classified per render
    cl::Buffer emptyCells;  // their empty flags on the device
  };

  // Uploads the bricks in the representation `interpolation` needs (stage upload,
  // T_LoadGPU), unless they are already there.
  void makeResident(Interpolation interpolation, StageTimer& timer) {
    if (resident_ && *resident_ == interpolation) return;
    auto scope = timer.measure(stage::upload);
    try {
      bricks_.clear();
      tables_.forget();  // new cells, and their flags' buffers: classified and uploaded anew
      resident_.reset();
      plan_.reset();
      if (block_.data.sparse()) {
        uploadSparse(interpolation, timer);
        return;
      }
      if (pageBrick_.get() == nullptr) {  // dense kernels take the sparse arguments unused
        pageBrick_ = cl::Buffer(context_.context(), CL_MEM_READ_ONLY, sizeof(cl_int));
        pageValue_ = cl::Buffer(context_.context(), CL_MEM_READ_ONLY, sizeof(cl_float));
      }
      format_ = deviceFormat(block_.data.type(), interpolation, device_.fp64);
      const bool image = interpolation == Interpolation::Filtered;
      const DeviceLimits limits = effectiveLimits(device_);
      BrickLimits brickLimits{limits.maxAllocation, limits.globalMemory, {0, 0, 0}};
      if (image) std::copy(std::begin(limits.image3dMax), std::end(limits.image3dMax), brickLimits.maxSide);
      plan_.emplace(block_, voxelSize(format_.type), brickLimits, "opencl on " + device_.label());
      double deviceSeconds = 0.0;
      for (std::size_t i = 0; i < plan_->bricks().size(); ++i) {
        const Volume voxels = convertVoxels(plan_->voxels(block_, static_cast<int>(i)), format_.type);
        ResidentBrick resident;
        resident.cells = MacroCells(voxels);
        resident.emptyCells =
            cl::Buffer(context_.context(), CL_MEM_READ_ONLY, resident.cells.emptyFlags().size() * sizeof(cl_uchar));
        cl::Event event;
        const auto bytes = static_cast<std::size_t>(voxels.byteSize());
        if (image) {
          const Index3& n = voxels.dims();
          resident.image =
              cl::Image3D(context_.context(), CL_MEM_READ_ONLY, format_.imageFormat, static_cast<std::size_t>(n.x),
                          static_cast<std::size_t>(n.y), static_cast<std::size_t>(n.z));
          const std::array<cl::size_type, 3> origin{0, 0, 0};
          const std::array<cl::size_type, 3> region{static_cast<cl::size_type>(n.x), static_cast<cl::size_type>(n.y),
                                                    static_cast<cl::size_type>(n.z)};
          queue_.enqueueWriteImage(resident.image, CL_TRUE, origin, region, 0, 0, voxels.bytes(), nullptr, &event);
        } else {
          resident.buffer = cl::Buffer(context_.context(), CL_MEM_READ_ONLY, bytes);
          queue_.enqueueWriteBuffer(resident.buffer, CL_TRUE, 0, bytes, voxels.bytes(), nullptr, &event);
        }
        deviceSeconds += eventSeconds(event);
        bricks_.push_back(std::move(resident));
      }
      queue_.finish();
      timer.count("device_upload_s", deviceSeconds);
      resident_ = interpolation;
    } catch (const cl::Error& e) {
      rethrowAsError(
          e, "uploading a block of " + std::to_string(block_.data.storageBytes()) + " bytes to " + device_.label());
    }
  }

  // A sparse field: its bricks, page tables and levels as they are, and one kernel brick over
  // the block's owned box in global index space.
  void uploadSparse(Interpolation interpolation, StageTimer& timer) {
    const SparseField& field = *block_.data.sparse();
    levels_ = device::deviceLevels(field, "opencl");
    const std::uint64_t largest = effectiveLimits(device_).maxAllocation;
    if (field.bricks().size() * sizeof(float) > largest)
      fail("opencl", "the sparse field's " + std::to_string(field.brickCount()) + " bricks need " +
                         std::to_string(field.bricks().size() * sizeof(float)) + " bytes, more than the " +
                         std::to_string(largest) + "-byte largest allocation of " + device_.label());
    format_ = {VoxelType::Float32, cl::ImageFormat(CL_R, CL_FLOAT), 1.0f};
    double deviceSeconds = 0.0;
    auto upload = [&](const void* data, std::size_t bytes) {
      cl::Buffer buffer(context_.context(), CL_MEM_READ_ONLY, std::max<std::size_t>(bytes, 4));
      if (bytes > 0) {
        cl::Event event;
        queue_.enqueueWriteBuffer(buffer, CL_TRUE, 0, bytes, data, nullptr, &event);
        deviceSeconds += eventSeconds(event);
      }
      return buffer;
    };
    ResidentBrick resident;
    resident.buffer = upload(field.bricks().data(), field.bricks().size() * sizeof(float));
    pageBrick_ = upload(field.pageBrick().data(), field.pageBrick().size() * sizeof(cl_int));
    pageValue_ = upload(field.pageValue().data(), field.pageValue().size() * sizeof(cl_float));
    resident.cells = MacroCells(block_.data);
    resident.emptyCells =
        cl::Buffer(context_.context(), CL_MEM_READ_ONLY, resident.cells.emptyFlags().size() * sizeof(cl_uchar));
    bricks_.push_back(std::move(resident));
    Brick whole;
    whole.dataLo = block_.fieldOrigin();
    whole.dims = field.geometry().dims;
    whole.box = block_.extent.ownedBox();
    whole.bytes = field.byteSize();
    sparseBricks_ = {whole};
    queue_.finish();
    timer.count("device_upload_s", deviceSeconds);
    resident_ = interpolation;
  }

  // The frame's table, and on the device the table and which cells it hides (part of T_LoadGPU):
  // built and uploaded again only when the transfer function, step or ray mode change.
  const SampleTable& prepareTable(const TransferFunction& tf, double dt, double unit, const Effects* effects,
                                  StageTimer& timer) {
    auto scope = timer.measure(stage::upload);
    // Pre-integrated frames classify the cells by that table (MacroCells::classifyPreIntegrated).
    const bool preIntegratedCells = effects && effects->preIntegrated && !block_.data.sparse();
    return tables_.prepare(tf, dt, unit, effects, timer, [&](const SampleTable& built) {
      uploadTable(built, preIntegratedCells ? cachedPreIntegratedTable(tf, dt, unit).get() : nullptr, timer);
    });
  }

  void uploadTable(const SampleTable& table, const PreIntegratedTable* preIntegrated, StageTimer& timer) {
    const std::size_t tableBytes = table.entries.size() * sizeof(glm::vec4);
    if (tableBytes_ != tableBytes) {
      table_ = cl::Buffer(context_.context(), CL_MEM_READ_ONLY, tableBytes);
      tableBytes_ = tableBytes;
    }
    std::vector<cl::Event> events(1);
    queue_.enqueueWriteBuffer(table_, CL_FALSE, 0, tableBytes, table.entries.data(), nullptr, &events[0]);
    // Which cells this table hides: classified on the host, a byte per cell to the device.
    emptyCells_ = 0;
    for (auto& brick : bricks_) {
      if (preIntegrated)
        brick.cells.classifyPreIntegrated(*preIntegrated);
      else
        brick.cells.classify(table);
      emptyCells_ += brick.cells.emptyCount();
    }
    if (emptyCells_ > 0)
      for (auto& brick : bricks_) {
        const auto& flags = brick.cells.emptyFlags();
        events.emplace_back();
        queue_.enqueueWriteBuffer(brick.emptyCells, CL_FALSE, 0, flags.size(), flags.data(), nullptr, &events.back());
      }
    queue_.finish();
    double deviceSeconds = 0.0;
    for (const auto& event : events) deviceSeconds += eventSeconds(event);
    timer.count("device_upload_s", deviceSeconds);
  }

  // The output image and the counters (part of T_LoadGPU).
  void uploadFrameData(const Image& image, StageTimer& timer) {
    auto scope = timer.measure(stage::upload);
    const std::size_t imageBytes = image.pixelCount() * sizeof(Rgba);
    const std::uint64_t maxAllocation = effectiveLimits(device_).maxAllocation;
    if (imageBytes > maxAllocation)
      fail("opencl", "a " + std::to_string(image.width()) + " x " + std::to_string(image.height()) +
                         " float RGBA image needs " + std::to_string(imageBytes) + " bytes, more than the " +
                         std::to_string(maxAllocation) + "-byte largest allocation of " + device_.label());
    if (imageBytes_ != imageBytes) {
      output_ = cl::Buffer(context_.context(), CL_MEM_READ_WRITE, imageBytes);
      imageBytes_ = imageBytes;
    }
    if (counterBuffer_.get() == nullptr)
      counterBuffer_ = cl::Buffer(context_.context(), CL_MEM_READ_WRITE, kCounterValues * sizeof(cl_uint));
    queue_.enqueueFillBuffer(counterBuffer_, cl_uint{0}, 0, kCounterValues * sizeof(cl_uint));
    timer.count("macrocells_empty", static_cast<double>(emptyCells_));
  }

  // The gradient method of a shaded frame (auto: precomputed when a quarter of the device's
  // memory holds the gradient volume and each brick's share fits one allocation), and the
  // bricks' precomputed gradients on the device, uploaded once per volume and upload.
  const GradientVolume* prepareGradients(const Effects* effects, StageTimer& timer) {
    auto scope = timer.measure(stage::upload);
    gradient_ = GradientMethod::Central;
    if (!effects || !effects->needsGradient()) return nullptr;
    const DeviceLimits limits = effectiveLimits(device_);
    std::uint64_t largestBrick = 0;
    for (const auto& brick : brickList()) largestBrick = std::max(largestBrick, gradientVolumeBytes(brick.dims));
    const bool fitsAllocation = largestBrick <= limits.maxAllocation;
    gradient_ = chooseGradient(effects->shading.gradient, block_.data, fitsAllocation ? limits.globalMemory / 4 : 0);
    if (gradient_ == GradientMethod::Precomputed && !fitsAllocation)
      fail("opencl", "effects.shading.gradient 'precomputed' needs " + std::to_string(largestBrick) +
                         " bytes in one allocation, more than the " + std::to_string(limits.maxAllocation) +
                         "-byte largest of " + device_.label() + " (choose central, trilinear or auto)");
    const GradientVolume* volume =
        gradients_.prepare(gradient_, block_.data, block_.extent.dataLo, block_.global, timer);
    if (!volume || bricks_.front().gradients.get() != nullptr) return volume;
    double deviceSeconds = 0.0;
    for (std::size_t i = 0; i < bricks_.size(); ++i) {
      const Brick& brick = brickList()[i];
      const GradientVolume part = volume->subBox(brick.dataLo, brick.dims);
      bricks_[i].gradients = cl::Buffer(context_.context(), CL_MEM_READ_ONLY, static_cast<std::size_t>(part.bytes()));
      cl::Event event;
      queue_.enqueueWriteBuffer(bricks_[i].gradients, CL_TRUE, 0, static_cast<std::size_t>(part.bytes()),
                                part.components.data(), nullptr, &event);
      deviceSeconds += eventSeconds(event);
    }
    timer.count("device_upload_s", deviceSeconds);
    return volume;
  }

  // The effects' constants and pre-integrated table (one-entry placeholders without effects).
  void uploadEffects(const Effects* effects, const TransferFunction& tf, double dt, double unit,
                     const GradientVolume* gradients, StageTimer& timer) {
    auto scope = timer.measure(stage::upload);
    DeviceEffectsData data = deviceEffectsData(effects, block_.global, tf, dt, unit, "opencl", gradients);
    const std::vector<glm::vec4>& preTable = data.preIntegratedEntries();
    // CL_MEM_COPY_HOST_PTR takes non-const pointers; it only reads them.
    effects_ =
        cl::Buffer(context_.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof data.constants, &data.constants);
    // The pre-integrated table only when it is another one (the cache hands the same table
    // back while the transfer function and step hold).
    if (preTable_.get() != nullptr && data.table == uploadedPreTable_) return;
    preTable_ = cl::Buffer(context_.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                           preTable.size() * sizeof(glm::vec4), const_cast<glm::vec4*>(preTable.data()));
    uploadedPreTable_ = data.table;
  }

  // The kernel variant this render needs.
  KernelFeatures features(const RenderParams& params) const {
    std::int64_t largest = 0;
    for (const auto& brick : brickList()) largest = std::max(largest, brick.dims.x * brick.dims.y * brick.dims.z);
    KernelFeatures f;
    f.fp64 = device_.fp64;
    f.voxel = format_.type;
    f.filtered = params.interpolation == Interpolation::Filtered;
    f.nearest = params.interpolation == Interpolation::Nearest;
    f.accumulate = brickList().size() > 1;
    f.wideIndex = largest >= (std::int64_t{1} << 31);
    f.lanes = laneCount(device_);
    f.skipEmpty = emptyCells_ > 0;
    f.sparse = block_.data.sparse() != nullptr;
    if (f.sparse) f.wideIndex = false;  // pages index bricks; offsets within a brick are small
    f.effects = activeEffects(params);
    f.gradient = gradient_;
    if (f.effects)  // pre-integrated cells were classified by its own table (prepareTable)
      f.skipEmpty = f.skipEmpty && (f.effects->skipsHiddenCells() || (f.effects->preIntegrated && !f.sparse));
    return f;
  }

  cl::Kernel& kernelFor(const RenderParams& params, bool& firstLaunch, StageTimer& timer) {
    const std::string options = kernelOptions(features(params));
    bool built = false;
    double seconds = 0.0;
    const cl::Program program = context_.program(options, built, seconds);
    firstLaunch = context_.claimFirstLaunch(options);
    // The build is a one-off per feature set and device: a counter, not a model stage.
    timer.count("kernel_builds", built ? 1.0 : 0.0);
    timer.count("kernel_build_s", seconds);
    auto found = kernels_.find(options);
    if (found == kernels_.end()) found = kernels_.emplace(options, cl::Kernel(program, "vl3_raycast")).first;
    return found->second;
  }

  Vl3Frame frameFor(const Camera& camera, const RenderParams& params, const SampleTable& table,
                    const Image& image) const {
    Vl3Frame frame{};
    device::fillFrame(frame, camera, params, table, image.width(), image.height(), format_.valueScale);
    return frame;
  }

  void setArguments(cl::Kernel& kernel, int brickIndex, Vl3Frame& frame, const Camera& camera, double dt) {
    const Brick& brick = brickList()[static_cast<std::size_t>(brickIndex)];
    const ResidentBrick& resident = bricks_[static_cast<std::size_t>(brickIndex)];
    device::fillBrick(frame, brick, resident.cells.grid());
    if (*resident_ == Interpolation::Filtered)
      kernel.setArg(0, resident.image);
    else
      kernel.setArg(0, resident.buffer);
    kernel.setArg(1, table_);
    kernel.setArg(2, resident.emptyCells);
    kernel.setArg(3, output_);
    kernel.setArg(4, counterBuffer_);
    kernel.setArg(5, frame);
    const RayBasis basis = RayGenerator(camera, std::max(frame.width, 1), std::max(frame.height, 1)).basis();
    if (device_.fp64)
      kernel.setArg(6, raySetup<RaySetup64>(camera, basis, block_.global, dt, brick));
    else
      kernel.setArg(6, raySetup<RaySetup32>(camera, basis, block_.global, dt, brick));
    kernel.setArg(7, pageBrick_);
    kernel.setArg(8, pageValue_);
    kernel.setArg(9, levels_);
    kernel.setArg(10, effects_);
    kernel.setArg(11, preTable_);
    if (resident.gradients.get() == nullptr && noGradients_.get() == nullptr)
      noGradients_ = cl::Buffer(context_.context(), CL_MEM_READ_ONLY, 8);
    kernel.setArg(12, resident.gradients.get() != nullptr ? resident.gradients : noGradients_);
  }

  // Some drivers (PoCL) finish compiling a kernel at its first launch: one launch over
  // no pixels right after the build keeps that out of the render stage.
  void warmUp(cl::Kernel& kernel, Vl3Frame frame, const Camera& camera, double dt, StageTimer& timer) {
    const auto start = std::chrono::steady_clock::now();
    frame.width = frame.height = 0;
    setArguments(kernel, 0, frame, camera, dt);
    queue_.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(kLocalSide, kLocalSide),
                                cl::NDRange(kLocalSide, kLocalSide));
    queue_.finish();
    timer.count("kernel_build_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }

  // Stage render (T_GPURender): one launch per brick, front to back, then clFinish.
  void castRays(cl::Kernel& kernel, Vl3Frame frame, const Camera& camera, double dt, const Image& image,
                StageTimer& timer) {
    auto scope = timer.measure(stage::render);
    // Work-items cover the block's footprint only (the kernel's bounds check trims the
    // last groups); pixels outside it keep the cleared buffer's zeros.
    const PixelRect footprint = blockFootprint(block_, camera, image.width(), image.height());
    const bool wholeImage =
        footprint.x0 == 0 && footprint.y0 == 0 && footprint.x1 == image.width() && footprint.y1 == image.height();
    if (brickList().size() > 1 || !wholeImage)
      queue_.enqueueFillBuffer(output_, cl_float{0.0f}, 0, image.pixelCount() * sizeof(Rgba));
    const auto round = [](int n) { return (static_cast<std::size_t>(n) + kLocalSide - 1) / kLocalSide * kLocalSide; };
    const cl::NDRange offset(static_cast<std::size_t>(footprint.x0), static_cast<std::size_t>(footprint.y0));
    const cl::NDRange global(round(footprint.x1 - footprint.x0), round(footprint.y1 - footprint.y0));
    const cl::NDRange local(kLocalSide, kLocalSide);
    std::vector<cl::Event> events;
    if (footprint.x0 < footprint.x1 && footprint.y0 < footprint.y1)
      for (const int i : plan_ ? plan_->order(camera) : std::vector<int>{0}) {
        setArguments(kernel, i, frame, camera, dt);
        events.emplace_back();
        queue_.enqueueNDRangeKernel(kernel, offset, global, local, nullptr, &events.back());
      }
    queue_.finish();
    double deviceSeconds = 0.0;
    for (const auto& event : events) deviceSeconds += eventSeconds(event);
    timer.count("device_render_s", deviceSeconds);
    timer.count("bricks", static_cast<double>(events.size()));
    timer.count("rays", static_cast<double>(image.pixelCount()));
  }

  // Stage readback (T_ReadBackGPU): the image and the counters to the host.
  void readBack(Image& image, StageTimer& timer) {
    auto scope = timer.measure(stage::readback);
    cl::Event event;
    queue_.enqueueReadBuffer(output_, CL_TRUE, 0, image.pixelCount() * sizeof(Rgba), image.pixels().data(), nullptr,
                             &event);
    std::vector<cl_uint> counts(kCounterValues);
    queue_.enqueueReadBuffer(counterBuffer_, CL_TRUE, 0, counts.size() * sizeof(cl_uint), counts.data());
    queue_.finish();
    timer.count("device_readback_s", eventSeconds(event));
    countDeviceCounters(timer, counts, VL3_COUNTER_SLOTS, !bricks_.empty() && bricks_.front().cells.marksTiles());
  }

  const DeviceInfo& device_;
  DeviceContext& context_;
  cl::CommandQueue queue_;
  Block block_;
  std::optional<BrickPlan> plan_;
  std::optional<Interpolation> resident_;
  DeviceFormat format_{VoxelType::UInt8, {}, 1.0f};
  std::vector<ResidentBrick> bricks_;
  std::vector<Brick> sparseBricks_;
  cl::Buffer pageBrick_, pageValue_;  // sparse page tables (one-entry placeholders for dense data)
  Vl3Levels levels_{};
  cl::Buffer table_, output_, counterBuffer_;
  cl::Buffer effects_, preTable_;  // Vl3Effects and the pre-integrated table of this render
  std::shared_ptr<const PreIntegratedTable> uploadedPreTable_;  // what preTable_ holds (null: the placeholder)
  std::size_t tableBytes_ = 0, imageBytes_ = 0;
  std::int64_t emptyCells_ = 0;                        // over all bricks, for the current table
  FrameTables tables_{true};                           // the table and the cells' flags as last uploaded
  GradientVolumes gradients_;                          // the block's precomputed gradients (bricks_ hold their parts)
  GradientMethod gradient_ = GradientMethod::Central;  // this frame's
  cl::Buffer noGradients_;                             // bound where a brick has no gradients
  std::map<std::string, cl::Kernel> kernels_;
};

// Availability: a device exists and the default kernel builds on the automatic choice.
void checkOpencl() {
  std::string whyNot;
  if (discoverDevices(whyNot).empty()) throw Error(whyNot);  // already says what is missing
  const DeviceInfo& device = selectDevice({});
  bool built = false;
  double seconds = 0.0;
  KernelFeatures defaults;
  defaults.fp64 = device.fp64;
  defaults.lanes = laneCount(device);
  contextFor(device).program(kernelOptions(defaults), built, seconds);
}

std::vector<std::string> openclDevices() {
  std::string whyNot;
  std::vector<std::string> lines;
  for (const auto& device : discoverDevices(whyNot)) lines.push_back(device.label());
  return lines;  // none found: the unavailability reason already says why
}

}  // namespace

void registerOpenclBackend(BackendRegistry& registry) {
  BackendRegistry::Entry entry;
  entry.name = "opencl";
  entry.priority = 5;  // below tbb: on CPUs tbb is the better default; GPUs are asked for by name
  entry.summary = "OpenCL ray caster (PoCL on CPUs, any OpenCL GPU): exact or filtered sampling, bricking";
  entry.available = probeOnce(checkOpencl);
  entry.factory = [](const BackendOptions& options) -> std::unique_ptr<Renderer> {
    return std::make_unique<OpenclRenderer>(options);
  };
  entry.details = openclDevices;
  registry.add(std::move(entry));
}

}  // namespace vl3::opencl

namespace vl3 {
void registerOpenclBackend(BackendRegistry& registry) { opencl::registerOpenclBackend(registry); }
}  // namespace vl3
