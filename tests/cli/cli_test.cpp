// The vl3 command as a user runs it: outputs, timings, progress, and bad input
// that must give a clear message, a non-zero exit and no output file.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_support.hpp"
#include "vl3/io.hpp"

namespace vl3 {
namespace {

namespace fs = std::filesystem;

using test::CommandResult;

CommandResult vl3(const std::string& args) { return test::runCommand(std::string(VL3_BINARY) + " " + args); }

// A fresh output path that does not exist yet.
std::string output(const std::string& name) {
  const std::string path = test::temporaryPath(name);
  fs::remove(path);
  return path;
}

void expectCleanFailure(const std::string& args, const std::string& outPath, const std::vector<std::string>& words) {
  const CommandResult run = vl3(args + " --out " + outPath);
  EXPECT_NE(run.exitCode, 0) << args;
  EXPECT_LT(run.exitCode, 128) << "crashed: " << args;
  EXPECT_NE(run.err.find("vl3: error"), std::string::npos) << run.err;
  for (const auto& word : words) EXPECT_NE(run.err.find(word), std::string::npos) << "'" << word << "' in: " << run.err;
  EXPECT_FALSE(fs::exists(outPath)) << "no output may be written on failure: " << args;
}

TEST(Cli, RendersAPngAndTimings) {
  const std::string png = output("ml.png"), timings = output("ml.timings.json");
  const CommandResult run = vl3("render --input synthetic:marschner-lobb:32 --size 80x60 --backend tbb --out " + png +
                                " --timings " + timings);
  ASSERT_EQ(run.exitCode, 0) << run.err;
  int w = 0, h = 0;
  readPngRgba8(png, w, h);
  EXPECT_EQ(w, 80);
  EXPECT_EQ(h, 60);
  const auto record = nlohmann::json::parse(readTextFile(timings));
  EXPECT_EQ(record["frame"], 0);
  EXPECT_EQ(record["backend"], "tbb");
  for (const auto name : kStageNames) EXPECT_TRUE(record["stages"].contains(std::string(name))) << name;
  EXPECT_GT(record["stages"]["render"].get<double>(), 0.0);
  EXPECT_GT(record["counters"]["samples"].get<double>(), 0.0);
  EXPECT_NE(run.out.find("render"), std::string::npos) << "the stage table is printed";
}

TEST(Cli, OrbitWritesNumberedFramesWithProgress) {
  const std::string png = output("orbit.png"), timings = output("orbit.timings.json");
  const CommandResult run =
      vl3("render --input synthetic:field:24 --size 32x32 --frames 3 --out " + png + " --timings " + timings);
  ASSERT_EQ(run.exitCode, 0) << run.err;
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(fs::exists(frameOutputPath(png, i, 3))) << i;
  EXPECT_NE(run.err.find("frame 3/3"), std::string::npos) << run.err;
  std::istringstream lines(readTextFile(timings));
  int count = 0;
  for (std::string line; std::getline(lines, line); ++count) EXPECT_EQ(nlohmann::json::parse(line)["frame"], count);
  EXPECT_EQ(count, 3);
}

TEST(Cli, EffectsFromTheSceneAndTheVariantThatRan) {
  const std::string scene = test::temporaryPath("effects.json"), png = output("effects.png"),
                    timings = output("effects.timings.json");
  std::ofstream(scene) << R"({"input": "synthetic:marschner-lobb:24", "size": "40x30", "backend": "tbb",
                             "effects": {"shading": {"specular": 0.5}, "clip_planes": [{"point": [0, 0, 0.2], "normal": [0, 0, 1]}]}})";
  const CommandResult run = vl3("render " + scene + " --verbose --out " + png + " --timings " + timings);
  ASSERT_EQ(run.exitCode, 0) << run.err;
  EXPECT_NE(run.err.find("kernel variant 'shade+clip' on backend tbb"), std::string::npos) << run.err;
  EXPECT_EQ(nlohmann::json::parse(readTextFile(timings))["effects"], "shade+clip");
  const CommandResult plain =
      vl3("render --input synthetic:marschner-lobb:24 --size 8x8 --verbose --quiet --out " + output("plain.png"));
  EXPECT_NE(plain.err.find("kernel variant 'plain'"), std::string::npos) << plain.err;
  std::ofstream(scene) << R"({"input": "synthetic:marschner-lobb:24", "size": "40x30", "effects": {"mode": "mip"}})";
  expectCleanFailure("render " + scene + " --blocks 2", output("mip.png"), {"maximum-intensity", "one block"});
  std::ofstream(scene) << R"({"input": "synthetic:marschner-lobb:24", "effects": {"mode": "isosurface"}})";
  expectCleanFailure("render " + scene, output("iso.png"), {"iso_value"});
}

TEST(Cli, SceneFileWithFlagOverride) {
  const std::string scene = test::temporaryPath("scene.json"), png = output("scene.png");
  std::ofstream(scene) << R"({"input": "synthetic:marschner-lobb:20", "size": "40x30", "backend": "reference",
                             "camera": {"azimuth": 10, "elevation": 5}})";
  const CommandResult run = vl3("render " + scene + " --size 20x10 --out " + png);
  ASSERT_EQ(run.exitCode, 0) << run.err;
  int w = 0, h = 0;
  readPngRgba8(png, w, h);
  EXPECT_EQ(w, 20);
  EXPECT_EQ(h, 10);
}

TEST(Cli, ListBackendsAndInfo) {
  const CommandResult list = vl3("--list-backends");
  EXPECT_EQ(list.exitCode, 0);
  EXPECT_NE(list.out.find("reference"), std::string::npos);
  EXPECT_NE(list.out.find("tbb"), std::string::npos);
  const CommandResult info = vl3("info " + test::sharedData("raw/headsq/quarter.nhdr"));
  ASSERT_EQ(info.exitCode, 0) << info.err;
  EXPECT_NE(info.out.find("64 x 64 x 93"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("int16"), std::string::npos);
  EXPECT_NE(info.out.find("3.2 3.2 1.5"), std::string::npos);
  EXPECT_NE(info.out.find("0 .. 3926"), std::string::npos);
  EXPECT_NE(info.out.find("histogram"), std::string::npos);
  const CommandResult raw =
      vl3("info " + test::sharedData("raw/nucleon/nucleon.raw") + " --dims 41,41,41 --type uint8");
  EXPECT_NE(raw.out.find("0 .. 249"), std::string::npos) << raw.err;
}

// A component left out of the build is listed with the option that turns it on (the minimal
// build leaves out binary swap, radix-k and the optional loaders and backends).
TEST(Cli, ComponentsLeftOutNameTheirOption) {
  const CommandResult list = vl3("--list-backends");
  ASSERT_EQ(list.exitCode, 0) << list.err;
  const Registries& registries = builtinRegistries();
  auto expectNamed = [&](const auto& registry) {
    for (const auto* entry : registry.entries()) {
      if (entry->compiled) continue;
      EXPECT_NE(list.out.find("reconfigure with -D" + entry->cmakeOption + "=ON"), std::string::npos)
          << entry->name << " left out, in:\n"
          << list.out;
    }
  };
  expectNamed(registries.backends);
  expectNamed(registries.compositors);
  expectNamed(registries.loaders);
  expectNamed(registries.blenders);
}

// The opencl backend as users meet it: its devices listed, a missing driver explained,
// a wrong device named, and a scene that asks for filtered sampling.
TEST(Cli, OpenclDevicesAndMissingDriver) {
  const auto* entry = builtinRegistries().backends.find("opencl");
  ASSERT_NE(entry, nullptr) << "opencl is always known by name";
  std::string whyNot;
  if (!entry->available(whyNot)) {
    if (test::backendRequired("opencl")) FAIL() << "opencl required but unavailable: " << whyNot;
    GTEST_SKIP() << "opencl unavailable: " << whyNot;
  }
  const CommandResult list = vl3("--list-backends");
  EXPECT_NE(list.out.find("platform 0 device 0: "), std::string::npos) << list.out;
  // No vendor driver for the ICD loader to find: unavailable, with the reason, exit 1 on use.
  const CommandResult none =
      test::runCommand("OCL_ICD_VENDORS=/nonexistent " + std::string(VL3_BINARY) + " --list-backends");
  EXPECT_EQ(none.exitCode, 0);
  EXPECT_NE(none.out.find("no OpenCL platform"), std::string::npos) << none.out;
  const std::string png = output("cl_never.png");
  const CommandResult run =
      test::runCommand("OCL_ICD_VENDORS=/nonexistent " + std::string(VL3_BINARY) +
                       " render --input synthetic:marschner-lobb:16 --backend opencl --out " + png);
  EXPECT_EQ(run.exitCode, 1);
  EXPECT_NE(run.err.find("backend 'opencl' is not available: no OpenCL platform"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(png));
  expectCleanFailure("render --input synthetic:marschner-lobb:16 --backend opencl --cl-device no-such-gpu", png,
                     {"--cl-device", "no OpenCL device matches", "platform 0 device 0"});
  // Filtered sampling from a scene file; the timings say which path and device ran.
  const std::string scene = test::temporaryPath("filtered.json"), out = output("filtered.png"),
                    timings = output("filtered.timings.json");
  writeTextAtomically(scene, R"({"input": "synthetic:marschner-lobb:24", "backend": "opencl",
                                  "interpolation": "filtered", "size": "48x40"})");
  const CommandResult filtered = vl3("render " + scene + " --out " + out + " --timings " + timings);
  ASSERT_EQ(filtered.exitCode, 0) << filtered.err;
  const auto record = nlohmann::json::parse(readTextFile(timings));
  EXPECT_EQ(record["interpolation"], "filtered");
  EXPECT_EQ(record["backend"], "opencl");
  EXPECT_NE(record["device"].get<std::string>().find("platform 0 device 0"), std::string::npos);
  EXPECT_GT(record["counters"]["device_render_s"].get<double>(), 0.0);
}

TEST(Cli, InterpolationIsCheckedAgainstTheBackend) {
  const std::string png = output("interp_never.png");
  expectCleanFailure("render --input synthetic:marschner-lobb:16 --backend tbb --interpolation filtered", png,
                     {"--interpolation", "tbb", "exact"});
  expectCleanFailure("render --input synthetic:marschner-lobb:16 --interpolation cubic", png,
                     {"--interpolation", "'cubic'"});
}

TEST(Cli, BadInputFailsCleanly) {
  const std::string png = output("never.png");
  const std::string data = VL3_TEST_DATA;
  expectCleanFailure("render --input " + data + "/missing.raw --dims 4,4,4 --type uint8", png,
                     {"missing.raw", "not found"});
  expectCleanFailure("render --input " + data + "/bad/truncated.raw --dims 4,4,4 --type uint8", png,
                     {"truncated.raw", "too short"});
  expectCleanFailure("render --input " + data + "/bad/too_long.raw --dims 4,4,4 --type uint8", png, {"too long"});
  expectCleanFailure("render --input " + data + "/bad/truncated.raw --dims 4,4,4 --type uint9", png,
                     {"--type", "uint9"});
  expectCleanFailure("render --input " + data + "/bad/truncated.raw --dims 4,0,4 --type uint8", png,
                     {"--dims", "dimension y is 0"});
  expectCleanFailure("render --input " + data + "/bad/truncated.raw --dims 4294967296,4294967296,4 --type uint8", png,
                     {"--dims", "overflow"});
  expectCleanFailure("render --input " + data + "/bad/missing_datafile.nhdr", png, {"missing.raw"});
  expectCleanFailure("render --input synthetic:field:8 --tf " + data + "/bad/unsorted_tf.json", png, {"not sorted"});
  expectCleanFailure("render --input synthetic:field:8 --tf " + data + "/bad/range_tf.json", png, {"outside [0, 1]"});
  expectCleanFailure("render --input synthetic:field:8 --size 0x100", png, {"--size", "out of range"});
  expectCleanFailure("render --input synthetic:field:8 --size 40000x100", png, {"--size", "32768"});
  expectCleanFailure("render --input synthetic:field:8 --backend cuda", png, {"unknown backend 'cuda'"});
  expectCleanFailure("render --input synthetic:field:8 --step 0", png, {"--step"});
  expectCleanFailure("render --input synthetic:field:8 --threads -2", png, {"--threads"});
}

TEST(Cli, UnknownFlagsAndSceneKeysAreNamed) {
  const std::string png = output("never2.png");
  expectCleanFailure("render --input synthetic:field:8 --azimut 3", png, {});
  const CommandResult run = vl3("render --input synthetic:field:8 --azimut 3");
  EXPECT_NE(run.err.find("--azimut"), std::string::npos) << run.err;
  const std::string scene = test::temporaryPath("bad_scene.json");
  std::ofstream(scene) << R"({"input": "synthetic:field:8", "camera": {"elevaton": 3}})";
  expectCleanFailure("render " + scene, png, {"camera.elevaton"});
}

TEST(Cli, InfoNamesTheLoaderArraysAndChoice) {
  if (!test::loaderCompiled("vti")) GTEST_SKIP() << "this build has no vti loader (VL3_LOADER_VTI=OFF)";
  const std::string piece =
      test::sharedData("amr/vtk_overlapping_amr/HierarchicalBoxDataset.v1.1/HierarchicalBoxDataset.v1.1_0.vti");
  const CommandResult run = vl3("info " + piece + " --array TestX --bins 4");
  ASSERT_EQ(run.exitCode, 0) << run.err;
  EXPECT_NE(run.out.find("loader   vti (read "), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("arrays   5"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("* #1 TestX  cell data, float64, 1 component(s)"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("    #0 VectorXYZ  cell data, float64, 3 component(s)"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("cell data: one sample at each cell centre"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("dims     4 x 3 x 3"), std::string::npos) << run.out;
  const CommandResult component = vl3("info " + test::sharedData("vtk/vase_4comp.vti") + " --component 9");
  EXPECT_EQ(component.exitCode, 1);
  EXPECT_NE(component.err.find("4 component(s), 0 to 3"), std::string::npos) << component.err;
}

// --grid names an OpenVDB grid (the same choice as --array); AMR folders say their levels.
TEST(Cli, GridAndAmrFieldChoices) {
  if (test::loaderCompiled("openvdb")) {
    const CommandResult grid = vl3("info " + test::sharedData("vdb/smoke.vdb") + " --grid density --bins 2");
    ASSERT_EQ(grid.exitCode, 0) << grid.err;
    EXPECT_NE(grid.out.find("* #0 density  float, fog volume"), std::string::npos) << grid.out;
    EXPECT_NE(grid.out.find("class fog volume, value type float, 1049275 active voxels"), std::string::npos)
        << grid.out;
    EXPECT_NE(grid.out.find("index box (1, 2, 1) .. (111, 223, 112)"), std::string::npos) << grid.out;
    EXPECT_NE(grid.out.find("active   1049275 voxels, 37.0"), std::string::npos) << grid.out;
    const CommandResult missing = vl3("info " + test::sharedData("vdb/smoke.vdb") + " --grid temperature");
    EXPECT_EQ(missing.exitCode, 1);
    EXPECT_NE(missing.err.find("no grid named 'temperature' (grids: #0 density"), std::string::npos) << missing.err;
  }
  const CommandResult plot = vl3("info " + test::sharedData("amr/amrex_plt1_Y") + " --array 'Y(O2)' --bins 2");
  ASSERT_EQ(plot.exitCode, 0) << plot.err;
  EXPECT_NE(plot.out.find("loader   amrex"), std::string::npos) << plot.out;
  EXPECT_NE(plot.out.find("* #3 Y(O2)"), std::string::npos) << plot.out;
  EXPECT_NE(plot.out.find("AMR level 2: 64 boxes"), std::string::npos) << plot.out;
  EXPECT_NE(plot.out.find("dims     32 x 32 x 32"), std::string::npos) << plot.out;
}

// One DICOM slice: read as a slab, said so by `vl3 info`, seen face on by default and with
// --slice, where an orbit camera set otherwise sees it at an angle.
TEST(Cli, ASingleDicomSliceRendersFaceOnWithSlice) {
  if (!test::loaderCompiled("dicom")) GTEST_SKIP() << "this build has no dicom loader (VL3_LOADER_DICOM=OFF)";
  const std::string slice = test::sharedData("dicom/pydicom/CT_small.dcm");
  const CommandResult info = vl3("info " + slice + " --bins 2");
  ASSERT_EQ(info.exitCode, 0) << info.err;
  EXPECT_NE(info.out.find("dims     128 x 128 x 2"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("one slice along z: rendered as a slab one spacing thick"), std::string::npos) << info.out;
  auto covered = [&](const std::string& flags) {
    const std::string png = output("ct_slice.png");
    const CommandResult run =
        vl3("render --input " + slice + " --size 64x64 --backend reference --projection orthographic " + flags +
            " --out " + png);
    EXPECT_EQ(run.exitCode, 0) << run.err;
    int w = 0, h = 0;
    const auto rgba = readPngRgba8(png, w, h);
    int lit = 0;
    for (std::size_t i = 0; i < rgba.size(); i += 4) lit += rgba[i] + rgba[i + 1] + rgba[i + 2] > 0;
    return lit;
  };
  const int faceOn = covered("--slice"), byDefault = covered(""), oblique = covered("--elevation 25");
  EXPECT_GT(faceOn, 64 * 64 / 5);  // the body in the square slice, face on
  EXPECT_EQ(byDefault, faceOn);    // a slab under the default orbit is seen face on
  EXPECT_GT(faceOn, oblique);
}

TEST(Cli, LoadStageReportsReadThroughput) {
  const std::string png = output("iron.png"), timings = output("iron.timings.json");
  const CommandResult run = vl3("render --input " + test::sharedData("vtk/ironProt.vtk") +
                                " --size 32x32 --backend reference --out " + png + " --timings " + timings);
  ASSERT_EQ(run.exitCode, 0) << run.err;
  const auto record = nlohmann::json::parse(readTextFile(timings));
  // At least the whole file's payload was read from disk, and a rate is reported beside it.
  EXPECT_GE(record["counters"]["load_bytes"].get<double>(), 314432.0);
  EXPECT_GT(record["counters"]["load_mb_per_s"].get<double>(), 0.0);
  EXPECT_GT(record["stages"]["load"].get<double>(), 0.0);
}

TEST(Cli, DicomFolderRendersThroughTheChosenSeries) {
  if (!test::loaderCompiled("dicom")) GTEST_SKIP() << "this build has no dicom loader (VL3_LOADER_DICOM=OFF)";
  const std::string png = output("ct.png");
  const CommandResult ambiguous = vl3("render --input " + test::sharedData("dicom/pydicom") + " --out " + png);
  EXPECT_EQ(ambiguous.exitCode, 1);
  EXPECT_NE(ambiguous.err.find("choose one with --array SERIES_UID"), std::string::npos) << ambiguous.err;
  EXPECT_FALSE(fs::exists(png));
  const CommandResult run = vl3("render --input " + test::sharedData("dicom/pydicom") +
                                " --array 1.3.6.1.4.1.5962.1.3.1.1.20040119072730.12322 --size 32x32 --out " + png);
  ASSERT_EQ(run.exitCode, 0) << run.err;
  EXPECT_TRUE(fs::exists(png));
}

}  // namespace
}  // namespace vl3
