// OpenCL discovery, device choice, per-device contexts and the kernel build cache;
// every OpenCL failure becomes a vl3::Error that names the call, the code and the device.
#include "cl_runtime.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <sstream>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/render/backend_support.hpp"

namespace vl3::opencl {
namespace embedded {
extern const char* const layout_h;
extern const char* const raycast_cl;
}  // namespace embedded

namespace {

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

bool isIndex(const std::string& text) {
  return !text.empty() && std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); });
}

DeviceLimits readLimits(const cl::Device& device) {
  DeviceLimits limits;
  limits.maxAllocation = device.getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
  limits.globalMemory = device.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
  limits.images = device.getInfo<CL_DEVICE_IMAGE_SUPPORT>() == CL_TRUE;
  if (limits.images) {
    limits.image3dMax[0] = static_cast<std::int64_t>(device.getInfo<CL_DEVICE_IMAGE3D_MAX_WIDTH>());
    limits.image3dMax[1] = static_cast<std::int64_t>(device.getInfo<CL_DEVICE_IMAGE3D_MAX_HEIGHT>());
    limits.image3dMax[2] = static_cast<std::int64_t>(device.getInfo<CL_DEVICE_IMAGE3D_MAX_DEPTH>());
  }
  return limits;
}

std::string typeName(cl_device_type type) {
  if (type & CL_DEVICE_TYPE_GPU) return "GPU";
  if (type & CL_DEVICE_TYPE_ACCELERATOR) return "accelerator";
  if (type & CL_DEVICE_TYPE_CPU) return "CPU";
  return "other";
}

DeviceInfo describe(const cl::Platform& platform, int platformIndex, const cl::Device& device, int deviceIndex) {
  DeviceInfo info;
  info.platformIndex = platformIndex;
  info.deviceIndex = deviceIndex;
  info.platformName = platform.getInfo<CL_PLATFORM_NAME>();
  info.name = device.getInfo<CL_DEVICE_NAME>();
  info.type = typeName(device.getInfo<CL_DEVICE_TYPE>());
  info.version = device.getInfo<CL_DEVICE_VERSION>();
  info.fp64 = device.getInfo<CL_DEVICE_EXTENSIONS>().find("cl_khr_fp64") != std::string::npos;
  info.computeUnits = static_cast<int>(device.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>());
  info.limits = readLimits(device);
  info.platform = platform;
  info.device = device;
  return info;
}

struct Discovery {
  std::vector<DeviceInfo> devices;
  std::string whyNot;
};

Discovery discover() {
  Discovery found;
  std::vector<cl::Platform> platforms;
  try {
    cl::Platform::get(&platforms);
  } catch (const cl::Error& e) {
    found.whyNot = "no OpenCL platform: the ICD loader found no driver (" + errorName(e.err()) +
                   "); install pocl-opencl-icd for CPUs or the GPU vendor's OpenCL driver, "
                   "listed in /etc/OpenCL/vendors";
    return found;
  }
  if (platforms.empty()) {
    found.whyNot = "no OpenCL platform: the ICD loader found no driver; install pocl-opencl-icd or a GPU driver";
    return found;
  }
  std::string problems;
  for (std::size_t p = 0; p < platforms.size(); ++p) {
    std::vector<cl::Device> devices;
    try {
      platforms[p].getDevices(CL_DEVICE_TYPE_ALL, &devices);
      for (std::size_t d = 0; d < devices.size(); ++d)
        found.devices.push_back(describe(platforms[p], static_cast<int>(p), devices[d], static_cast<int>(d)));
    } catch (const cl::Error& e) {
      problems += " platform " + std::to_string(p) + ": " + std::string(e.what()) + " " + errorName(e.err()) + ";";
    }
  }
  if (found.devices.empty())
    found.whyNot = "OpenCL platform(s) found but no device (" + std::to_string(platforms.size()) + " platform(s);" +
                   problems + " a GPU driver may not be loaded)";
  return found;
}

const Discovery& discovery() {
  static const Discovery found = discover();
  return found;
}

std::string deviceList(const std::vector<DeviceInfo>& devices) {
  std::string list;
  for (const auto& device : devices) list += "\n  " + device.label();
  return list;
}

int typeRank(const DeviceInfo& device) {
  if (device.type == "GPU") return 0;
  if (device.type == "accelerator") return 1;
  return 2;
}

}  // namespace

std::string DeviceInfo::label() const {
  return "platform " + std::to_string(platformIndex) + " device " + std::to_string(deviceIndex) + ": " + name + " (" +
         type + ", " + platformName + ", " + version + (fp64 ? ", fp64" : ", no fp64") + ")";
}

DeviceLimits effectiveLimits(const DeviceInfo& info) {
  DeviceLimits limits = info.limits;
  if (const auto alloc = positiveEnvironmentValue("VL3_CL_MAX_ALLOC_BYTES"))
    limits.maxAllocation = std::min(limits.maxAllocation, alloc);
  if (const auto global = positiveEnvironmentValue("VL3_CL_GLOBAL_MEM_BYTES"))
    limits.globalMemory = std::min(limits.globalMemory, global);
  if (const auto side = positiveEnvironmentValue("VL3_CL_MAX_IMAGE_SIDE"))
    for (auto& axis : limits.image3dMax) axis = std::min<std::int64_t>(axis, static_cast<std::int64_t>(side));
  return limits;
}

const std::vector<DeviceInfo>& discoverDevices(std::string& whyNot) {
  whyNot = discovery().whyNot;
  return discovery().devices;
}

const DeviceInfo& selectDevice(const BackendOptions& options) {
  std::string whyNot;
  const auto& devices = discoverDevices(whyNot);
  if (devices.empty()) fail("opencl", whyNot);
  std::vector<const DeviceInfo*> candidates;
  for (const auto& device : devices) {
    const std::string p = options.get("cl_platform");
    const bool platformMatches =
        p.empty() || (isIndex(p) ? device.platformIndex == std::stoi(p)
                                 : lower(device.platformName).find(lower(p)) != std::string::npos);
    const std::string d = options.get("cl_device");
    const bool deviceMatches = d.empty() || (isIndex(d) ? device.deviceIndex == std::stoi(d)
                                                        : lower(device.name).find(lower(d)) != std::string::npos);
    if (platformMatches && deviceMatches) candidates.push_back(&device);
  }
  if (candidates.empty())
    fail("--cl-platform/--cl-device", "no OpenCL device matches platform '" + options.get("cl_platform") +
                                          "' device '" + options.get("cl_device") + "'; found:" + deviceList(devices));
  // Automatic: the most capable kind first, then discovery order; ranks on one node
  // take that kind's devices in turn (one rank per device).
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const DeviceInfo* a, const DeviceInfo* b) { return typeRank(*a) < typeRank(*b); });
  if (!options.get("cl_device").empty()) return *candidates.front();
  std::size_t sameKind = 0;
  while (sameKind < candidates.size() && typeRank(*candidates[sameKind]) == typeRank(*candidates.front())) ++sameKind;
  return *candidates[static_cast<std::size_t>(localRankOnNode()) % sameKind];
}

DeviceContext::DeviceContext(const DeviceInfo& info) : info_(info) {
  try {
    context_ = cl::Context(info.device);
  } catch (const cl::Error& e) {
    rethrowAsError(e, "creating a context on " + info.label());
  }
}

cl::CommandQueue DeviceContext::makeQueue() const {
  try {
    return cl::CommandQueue(context_, info_.device, CL_QUEUE_PROFILING_ENABLE);
  } catch (const cl::Error& e) {
    rethrowAsError(e, "creating a command queue on " + info_.label());
  }
}

cl::Program DeviceContext::program(const std::string& options, bool& built, double& seconds) {
  std::lock_guard<std::mutex> lock(mutex_);
  built = false;
  seconds = 0.0;
  const auto found = programs_.find(options);
  if (found != programs_.end()) return found->second;
  const auto start = std::chrono::steady_clock::now();
  cl::Program program = buildProgram(context_, info_, kernelSources(), options);
  seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  built = true;
  programs_.emplace(options, program);
  return program;
}

bool DeviceContext::claimFirstLaunch(const std::string& options) {
  std::lock_guard<std::mutex> lock(mutex_);
  bool& launched = launched_[options];
  const bool first = !launched;
  launched = true;
  return first;
}

cl::Program::Sources kernelSources(const std::vector<std::pair<std::string, std::string>>& extra) {
  cl::Program::Sources sources;
  auto add = [&](const std::string& name, const std::string& text) {
    sources.push_back("#line 1 \"" + name + "\"\n" + text);
  };
  add("layout.h", embedded::layout_h);
  add("raycast.cl", embedded::raycast_cl);
  for (const auto& [name, text] : extra) add(name, text);
  return sources;
}

cl::Program buildProgram(const cl::Context& context, const DeviceInfo& info, const cl::Program::Sources& sources,
                         const std::string& options) {
  cl::Program program(context, sources);
  try {
    program.build(std::vector<cl::Device>{info.device}, options.c_str());
  } catch (const cl::Error& e) {
    std::string log;
    try {
      log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(info.device);
    } catch (const cl::Error&) {
      log = "(no build log)";
    }
    fail("opencl", "kernel build failed on " + info.label() + " (" + errorName(e.err()) + ") with options '" + options +
                       "'; compiler log:\n" + log);
  }
  return program;
}

DeviceContext& contextFor(const DeviceInfo& info) {
  static std::mutex mutex;
  static std::map<const DeviceInfo*, std::unique_ptr<DeviceContext>> contexts;
  std::lock_guard<std::mutex> lock(mutex);
  auto& context = contexts[&info];
  if (!context) context = std::make_unique<DeviceContext>(info);
  return *context;
}

std::string errorName(cl_int code) {
  switch (code) {
    case CL_DEVICE_NOT_FOUND:
      return "CL_DEVICE_NOT_FOUND";
    case CL_DEVICE_NOT_AVAILABLE:
      return "CL_DEVICE_NOT_AVAILABLE";
    case CL_COMPILER_NOT_AVAILABLE:
      return "CL_COMPILER_NOT_AVAILABLE";
    case CL_MEM_OBJECT_ALLOCATION_FAILURE:
      return "CL_MEM_OBJECT_ALLOCATION_FAILURE";
    case CL_OUT_OF_RESOURCES:
      return "CL_OUT_OF_RESOURCES";
    case CL_OUT_OF_HOST_MEMORY:
      return "CL_OUT_OF_HOST_MEMORY";
    case CL_IMAGE_FORMAT_NOT_SUPPORTED:
      return "CL_IMAGE_FORMAT_NOT_SUPPORTED";
    case CL_BUILD_PROGRAM_FAILURE:
      return "CL_BUILD_PROGRAM_FAILURE";
    case CL_INVALID_VALUE:
      return "CL_INVALID_VALUE";
    case CL_INVALID_PLATFORM:
      return "CL_INVALID_PLATFORM";
    case CL_INVALID_DEVICE:
      return "CL_INVALID_DEVICE";
    case CL_INVALID_BUFFER_SIZE:
      return "CL_INVALID_BUFFER_SIZE";
    case CL_INVALID_IMAGE_SIZE:
      return "CL_INVALID_IMAGE_SIZE";
    case CL_INVALID_BUILD_OPTIONS:
      return "CL_INVALID_BUILD_OPTIONS";
    case CL_INVALID_KERNEL_ARGS:
      return "CL_INVALID_KERNEL_ARGS";
    case CL_INVALID_WORK_GROUP_SIZE:
      return "CL_INVALID_WORK_GROUP_SIZE";
    case CL_INVALID_ARG_SIZE:
      return "CL_INVALID_ARG_SIZE";
    case -1001:
      return "CL_PLATFORM_NOT_FOUND_KHR";
    default:
      return "OpenCL error " + std::to_string(code);
  }
}

void rethrowAsError(const cl::Error& error, const std::string& context) {
  fail("opencl", context + ": " + error.what() + " returned " + errorName(error.err()));
}

double eventSeconds(const cl::Event& event) {
  const auto start = event.getProfilingInfo<CL_PROFILING_COMMAND_START>();
  const auto end = event.getProfilingInfo<CL_PROFILING_COMMAND_END>();
  return end > start ? static_cast<double>(end - start) * 1e-9 : 0.0;
}

}  // namespace vl3::opencl
