// The OpenCL runtime as vl3 uses it: platform and device discovery, the choice of
// device by --cl-platform / --cl-device, one context per device, cached kernel builds.
#pragma once
#define CL_HPP_TARGET_OPENCL_VERSION 120
#define CL_HPP_MINIMUM_OPENCL_VERSION 120
#define CL_HPP_ENABLE_EXCEPTIONS
#include <CL/opencl.hpp>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "vl3/renderer.hpp"

namespace vl3::opencl {

// Sizes a brick must respect, as the device reports them.
struct DeviceLimits {
  std::uint64_t maxAllocation = 0;
  std::uint64_t globalMemory = 0;
  std::int64_t image3dMax[3] = {0, 0, 0};
  bool images = false;
};

struct DeviceInfo {
  int platformIndex = 0;
  int deviceIndex = 0;  // within its platform
  std::string platformName;
  std::string name;
  std::string type;  // "GPU", "CPU", "accelerator"
  std::string version;
  bool fp64 = false;
  int computeUnits = 0;
  DeviceLimits limits;
  cl::Platform platform;
  cl::Device device;

  std::string label() const;  // "platform 0 device 1: NAME (GPU, OpenCL 3.0 ...)"
};

// Every device of every platform, found once per process. Empty with whyNot set
// when there is none (no ICD loader entry, no platform, no device).
const std::vector<DeviceInfo>& discoverDevices(std::string& whyNot);

// The device the options name, or the automatic choice (the GPUs, else accelerators, else
// the first device; ranks on one node take the GPUs in turn by local rank). Throws
// vl3::Error listing the devices found.
const DeviceInfo& selectDevice(const BackendOptions& options);

// The device's limits, lowered by VL3_CL_MAX_ALLOC_BYTES, VL3_CL_GLOBAL_MEM_BYTES and
// VL3_CL_MAX_IMAGE_SIDE where set (read at each call: a testing aid for bricking and
// refusal on a device with ample memory).
DeviceLimits effectiveLimits(const DeviceInfo& info);

// One context per device for the whole process, with its cache of built programs.
class DeviceContext {
 public:
  explicit DeviceContext(const DeviceInfo& info);
  const DeviceInfo& info() const { return info_; }
  const cl::Context& context() const { return context_; }
  // A new in-order queue with profiling, for one renderer.
  cl::CommandQueue makeQueue() const;
  // The ray-casting program built with these -D options; built at most once per
  // options string. `built` tells whether this call compiled it. Build failures
  // throw vl3::Error with the compiler's log.
  cl::Program program(const std::string& options, bool& built, double& seconds);
  // True exactly once per options string: the caller launches it first (and warms it up).
  bool claimFirstLaunch(const std::string& options);

 private:
  const DeviceInfo& info_;
  cl::Context context_;
  std::mutex mutex_;
  std::map<std::string, cl::Program> programs_;
  std::map<std::string, bool> launched_;
};

DeviceContext& contextFor(const DeviceInfo& info);

// The ray caster's sources as the device compiles them: the shared layout header, then
// raycast.cl, then `extra` (the mirror tests' kernels), each opened by a #line naming it so
// compiler messages give the file's own line numbers.
cl::Program::Sources kernelSources(const std::vector<std::pair<std::string, std::string>>& extra = {});

// `sources` built for `info` in `context`; a failure throws vl3::Error with the options and
// the compiler's log.
cl::Program buildProgram(const cl::Context& context, const DeviceInfo& info, const cl::Program::Sources& sources,
                         const std::string& options);

// The name of an OpenCL error code ("CL_OUT_OF_RESOURCES").
std::string errorName(cl_int code);
// Rethrows the OpenCL error in flight as vl3::Error naming the call and the code.
[[noreturn]] void rethrowAsError(const cl::Error& error, const std::string& context);

// Device seconds between an event's start and end (profiling queues only).
double eventSeconds(const cl::Event& event);

}  // namespace vl3::opencl
