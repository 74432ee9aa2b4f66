// Registry: every compiled backend and loader is listed, auto picks the best
// available one, and unknown or uncompiled names give errors that say why.
#include "vl3/registry.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>

#include "test_support.hpp"
#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/render/backend_support.hpp"

namespace vl3 {
namespace {

TEST(Registry, BuiltinBackendsAndLoaders) {
  const auto& r = builtinRegistries();
  ASSERT_NE(r.backends.find("reference"), nullptr);
  ASSERT_NE(r.backends.find("tbb"), nullptr);
  for (const char* name : {"raw", "nrrd", "metaimage", "synthetic"}) EXPECT_NE(r.loaders.find(name), nullptr) << name;
  EXPECT_EQ(r.backends.resolve("auto", "backend").name, "tbb");
  EXPECT_EQ(r.backends.create("reference", "backend")->name(), "reference");
}

TEST(Registry, UnknownNameListsTheKnownOnes) {
  try {
    builtinRegistries().backends.resolve("cuda", "backend");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown backend 'cuda'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("reference"), std::string::npos) << e.what();
  }
}

TEST(Registry, NotCompiledEntryNamesItsCMakeOption) {
  BackendRegistry registry;
  registry.addNotCompiled("opencl", "VL3_BACKEND_OPENCL", "OpenCL headers not found");
  try {
    registry.resolve("opencl", "backend");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("-DVL3_BACKEND_OPENCL=ON"), std::string::npos) << e.what();
  }
  EXPECT_THROW(registry.resolve("auto", "backend"), Error);
}

// Device backends spread the ranks of one node over its devices by local rank.
TEST(Registry, LocalRankComesFromTheLauncher) {
  for (const char* name :
       {"OMPI_COMM_WORLD_LOCAL_RANK", "MPI_LOCALRANKID", "MV2_COMM_WORLD_LOCAL_RANK", "SLURM_LOCALID"})
    ::unsetenv(name);
  EXPECT_EQ(localRankOnNode(), 0);
  {
    test::ScopedEnvironment slurm("SLURM_LOCALID", "3");
    EXPECT_EQ(localRankOnNode(), 3);
    test::ScopedEnvironment openMpi("OMPI_COMM_WORLD_LOCAL_RANK", "1");
    EXPECT_EQ(localRankOnNode(), 1) << "Open MPI's variable comes first";
    test::ScopedEnvironment garbage("OMPI_COMM_WORLD_LOCAL_RANK", "x7");
    EXPECT_EQ(localRankOnNode(), 3) << "an unreadable value is ignored";
  }
  EXPECT_EQ(localRankOnNode(), 0);
}

// The host memory the tbb and llvmpipe budgets take is the kernel's MemTotal, to the byte.
TEST(BackendSupport, HostMemoryIsTheKernelsTotal) {
  std::ifstream meminfo("/proc/meminfo");  // its size reads as 0: streamed, not read whole
  std::string key, unit;
  std::uint64_t kibibytes = 0;
  while (meminfo >> key >> kibibytes >> unit && key != "MemTotal:") {
  }
  ASSERT_EQ(key, "MemTotal:");
  EXPECT_EQ(unit, "kB");
  EXPECT_EQ(hostMemoryBytes(), kibibytes * 1024);
}

// Suites instantiate over the backends available here; this is the guard that a backend the
// setup installed (VL3_REQUIRE_BACKENDS) is among them, so their lists cannot shrink silently.
TEST(RequiredBackends, RunHere) {
  const char* list = std::getenv("VL3_REQUIRE_BACKENDS");
  if (!list) GTEST_SKIP() << "VL3_REQUIRE_BACKENDS is not set: no backend is required";
  std::string names(list);
  std::replace(names.begin(), names.end(), ',', ' ');
  for (const auto& name : splitWords(names)) EXPECT_TRUE(test::requireBackend(name)) << name;
}

}  // namespace
}  // namespace vl3
