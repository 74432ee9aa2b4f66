// `mpiexec -n N vl3 render` as a user runs it: the same image as one rank, reduced
// timings, and failures (a rank that fails, a scene that differs) that end quickly.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_support.hpp"
#include "vl3/compositor.hpp"
#include "vl3/io.hpp"
#include "vl3/registry.hpp"
#include "vl3/wire.hpp"

namespace vl3 {
namespace {

using test::CommandResult;

CommandResult run(const std::string& command) { return test::runCommand(command); }

std::string mpiexec(int ranks) {
  return std::string("OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 timeout 120 ") + VL3_MPIEXEC +
         " --oversubscribe -n " + std::to_string(ranks) + " ";
}

std::vector<std::uint8_t> pixels(const std::string& png) {
  int w = 0, h = 0;
  return readPngRgba8(png, w, h);
}

const std::string kScene = std::string(" render --input ") + VL3_SHARED_DATA +
                           "/raw/headsq/quarter.nhdr --size 96x96 --azimuth 40 --elevation 15 --early-termination 1";

TEST(MpiCli, EveryCompositorAndRankCountGivesTheSingleRankImage) {
  const std::string single = test::temporaryPath("single.png");
  ASSERT_EQ(run(std::string(VL3_BINARY) + kScene + " --out " + single).exitCode, 0);
  const auto expected = pixels(single);
  for (const char* compositor : {"serial-direct-send", "parallel-direct-send", "binary-swap", "radix-k"})
    for (int ranks : {1, 2, 3, 4, 8}) {
      const std::string out = test::temporaryPath("mpi.png");
      std::filesystem::remove(out);
      const auto result = run(mpiexec(ranks) + VL3_BINARY + kScene + " --compositor " + compositor + " --out " + out);
      ASSERT_EQ(result.exitCode, 0) << compositor << " " << ranks << ": " << result.err;
      const auto actual = pixels(out);
      int worst = 0;
      for (std::size_t i = 0; i < actual.size(); ++i) worst = std::max(worst, std::abs(actual[i] - expected[i]));
      EXPECT_LE(worst, 1) << compositor << ", " << ranks << " ranks";  // float rounding may flip a last bit
    }
}

// --wire: each format within its error bound of one rank's image (in 8-bit levels, plus the
// last level's rounding), fewer bytes the narrower it is, and the record says which was used
// and, for auto, why. With messages: in place (the default on one node) few pixels travel.
TEST(MpiCli, WireFormatsStayWithinTheirBoundsAndTheRecordSaysWhich) {
  const std::string single = test::temporaryPath("wire_single.png");
  ASSERT_EQ(run(std::string(VL3_BINARY) + kScene + " --out " + single).exitCode, 0);
  const auto expected = pixels(single);
  for (const char* compositor : {"parallel-direct-send", "binary-swap"})
    for (int ranks : {2, 3, 4}) {
      double floatPixels = 0;
      std::map<std::string, double> bytes;
      for (const char* wire : {"float32", "half", "rgba8", "auto"}) {
        const std::string out = test::temporaryPath("wire.png"), timings = test::temporaryPath("wire.json");
        const auto result = run(mpiexec(ranks) + VL3_BINARY + kScene + " --compositor " + compositor + " --wire " +
                                wire + " --compress --shared-memory off --out " + out + " --timings " + timings);
        ASSERT_EQ(result.exitCode, 0) << compositor << " " << ranks << " " << wire << ": " << result.err;
        const auto record = nlohmann::json::parse(readTextFile(timings));
        const std::string used = record["wire"];
        if (std::string(wire) == "auto") {
          EXPECT_EQ(record["wire_auto"]["chosen"], used);
          EXPECT_GT(record["wire_auto"]["stages"].get<int>(), 0);
          // The chosen format's bound fits the budget and every smaller one's does not.
          const double budget = record["wire_auto"]["budget"].get<double>();
          const auto& bounds = record["wire_auto"]["bounds"];
          if (used != "float32") {
            EXPECT_LE(bounds[used].get<double>(), budget) << compositor << ", " << ranks;
          }
          for (const std::string smaller : {"rgba8", "half"}) {
            if (smaller == used) break;
            EXPECT_GT(bounds[smaller].get<double>(), budget) << smaller << ", " << compositor << ", " << ranks;
          }
        } else {
          EXPECT_EQ(used, wire);
        }
        const ExchangeShape* shape = findExchange(builtinRegistries().exchanges, compositor);
        ASSERT_NE(shape, nullptr);
        const double bound = wireErrorBound(*wireFormatNamed(used), wireEncodings(*shape, ranks, true));
        const auto actual = pixels(out);
        int worst = 0;
        for (std::size_t i = 0; i < actual.size(); ++i) worst = std::max(worst, std::abs(actual[i] - expected[i]));
        EXPECT_LE(worst, static_cast<int>(std::ceil(bound * 255)) + 1) << compositor << ", " << ranks << ", " << wire;
        // The same pixels and runs travel (--compress: the partials' transparent spans are the same
        // in every format), so what a format saves is its bytes less per visible pixel, 8 for half and
        // 12 for rgba8; to 1%, since later rounds' spans follow the rounded values.
        const double sent = record["counters"]["pixels_sent"].get<double>();
        bytes[wire] = record["counters"]["bytes_sent"].get<double>();
        if (std::string(wire) == "float32") floatPixels = sent;
        EXPECT_EQ(sent, floatPixels) << compositor << ", " << ranks << ", " << wire;
        EXPECT_GT(record["counters"]["pixels_sent"].get<double>(), 0.0);
      }
      const double halfSaves = bytes["float32"] - bytes["half"], byteSaves = bytes["float32"] - bytes["rgba8"];
      EXPECT_GT(halfSaves, 0.0) << compositor << ", " << ranks;
      EXPECT_NEAR(halfSaves * 12, byteSaves * 8, 0.01 * byteSaves * 8) << compositor << ", " << ranks;
    }
  const auto bad = run(mpiexec(2) + VL3_BINARY + kScene + " --wire fp16 --out " + test::temporaryPath("bad.png"));
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_NE(bad.err.find("--wire"), std::string::npos) << bad.err;
}

// Each rank encodes its rows and rank 0 joins the compressed pieces: the PNG decodes to exactly
// the image gathered whole and encoded on rank 0, for every compositor; the record has the
// encode and stream stages and the bytes streamed.
TEST(MpiCli, PerRankEncodingWritesTheImageEncodedOnRankZero) {
  for (const char* compositor : {"serial-direct-send", "parallel-direct-send", "binary-swap", "radix-k"})
    for (int ranks : {1, 2, 3, 4}) {
      const std::string pieces = test::temporaryPath("pieces.png"), root = test::temporaryPath("root.png"),
                        timings = test::temporaryPath("pieces.json");
      // float32: the gather to rank 0 would be one more rounding in a narrower format.
      const std::string common =
          mpiexec(ranks) + VL3_BINARY + kScene + " --compositor " + compositor + " --wire float32";
      ASSERT_EQ(run(common + " --out " + pieces + " --timings " + timings).exitCode, 0) << compositor << " " << ranks;
      ASSERT_EQ(run(common + " --encode-on root --out " + root).exitCode, 0) << compositor << " " << ranks;
      EXPECT_EQ(pixels(pieces), pixels(root)) << compositor << ", " << ranks << " ranks";
      std::ifstream lines(timings);
      std::string line;
      ASSERT_TRUE(std::getline(lines, line));
      const auto record = nlohmann::json::parse(line);
      EXPECT_GT(record["stages"]["encode"].get<double>(), 0.0);
      if (ranks > 1) {
        EXPECT_GT(record["stages"]["stream"].get<double>(), 0.0);
      }
      EXPECT_EQ(record["counters"]["encoded_pixels"].get<double>(), 96.0 * 96.0);
      EXPECT_GT(record["counters"]["stream_bytes"].get<double>(), 0.0);
    }
}

// Sparse and AMR inputs: each rank reads the leaves or boxes near its block (probe and
// loadRegion), and the image is the one a single rank renders.
void expectRanksGiveTheSingleRankImage(const std::string& loader, const std::string& input, const std::string& tag) {
  if (!builtinRegistries().loaders.find(loader)) GTEST_SKIP() << "built without the " << loader << " loader";
  const std::string scene = " render --input " + input + " --size 80x80 --early-termination 1";
  const std::string single = test::temporaryPath(tag + "_single.png");
  const std::string timings = test::temporaryPath(tag + "_timings.json");
  ASSERT_EQ(run(std::string(VL3_BINARY) + scene + " --out " + single + " --timings " + timings).exitCode, 0);
  const auto expected = pixels(single);
  const double wholeBytes = nlohmann::json::parse(readTextFile(timings))["counters"]["volume_bytes"].get<double>();
  EXPECT_GT(wholeBytes, 0.0);
  for (const char* compositor : {"parallel-direct-send", "radix-k"})
    for (int ranks : {2, 4}) {
      const std::string out = test::temporaryPath(tag + "_mpi.png");
      std::filesystem::remove(out);
      const auto result = run(mpiexec(ranks) + VL3_BINARY + scene + " --compositor " + compositor + " --out " + out +
                              " --timings " + timings);
      ASSERT_EQ(result.exitCode, 0) << compositor << " " << ranks << ": " << result.err;
      // Each rank holds its block's window of the field (bricks and page tables), less than the whole.
      const auto record = nlohmann::json::parse(readTextFile(timings));
      EXPECT_LT(record["counters_max_rank"]["volume_bytes"].get<double>(), wholeBytes) << ranks << " ranks";
      const auto actual = pixels(out);
      ASSERT_EQ(actual.size(), expected.size());
      int worst = 0;
      for (std::size_t i = 0; i < actual.size(); ++i) worst = std::max(worst, std::abs(actual[i] - expected[i]));
      EXPECT_LE(worst, 1) << compositor << ", " << ranks << " ranks";
    }
}

TEST(MpiCli, SparseGridRanksGiveTheSingleRankImage) {
  expectRanksGiveTheSingleRankImage("openvdb", std::string(VL3_SHARED_DATA) + "/vdb/smoke.vdb", "vdb");
}

TEST(MpiCli, AmrexPlotfileRanksGiveTheSingleRankImage) {
  expectRanksGiveTheSingleRankImage("amrex", std::string(VL3_SHARED_DATA) + "/amr/amrex_plt1_Y --array 'Y(H2)'",
                                    "amrex");
}

// A one-slice volume is a slab of two planes: ranks split it, a rank may hold one plane (read
// by region from a 2D NRRD) or get its block scattered (a DICOM slice), and the face-on image
// is the one-rank image.
TEST(MpiCli, OneSliceRanksGiveTheSingleRankImage) {
  const std::string nrrd = test::temporaryPath("mpi_slice.nrrd");
  std::string bytes;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 48; ++x) bytes += static_cast<char>((x * 5 + y * 3) % 256);
  std::ofstream(nrrd, std::ios::binary) << "NRRD0004\ntype: uint8\ndimension: 2\nsizes: 48 40\nencoding: raw\n\n"
                                        << bytes;
  std::vector<std::string> inputs{nrrd};
  if (builtinRegistries().loaders.find("dicom"))
    inputs.push_back(std::string(VL3_SHARED_DATA) + "/dicom/pydicom/CT_small.dcm");
  for (const std::string& input : inputs) {
    const std::string scene = " render --input " + input + " --slice --size 64x64 --early-termination 1";
    const std::string single = test::temporaryPath("slice_single.png");
    ASSERT_EQ(run(std::string(VL3_BINARY) + scene + " --out " + single).exitCode, 0) << input;
    const auto expected = pixels(single);
    for (int ranks : {2, 3}) {
      const std::string out = test::temporaryPath("slice_mpi.png");
      std::filesystem::remove(out);
      const auto result = run(mpiexec(ranks) + VL3_BINARY + scene + " --out " + out);
      ASSERT_EQ(result.exitCode, 0) << input << ", " << ranks << " ranks: " << result.err;
      const auto actual = pixels(out);
      ASSERT_EQ(actual.size(), expected.size());
      int worst = 0, lit = 0;
      for (std::size_t i = 0; i < actual.size(); ++i) {
        worst = std::max(worst, std::abs(actual[i] - expected[i]));
        lit += i % 4 != 3 && actual[i] > 0;
      }
      EXPECT_LE(worst, 1) << input << ", " << ranks << " ranks";
      EXPECT_GT(lit, 64 * 64 / 4) << input << ": the slice shows";
    }
  }
}

TEST(MpiCli, OverlappingAmrRanksGiveTheSingleRankImage) {
  expectRanksGiveTheSingleRankImage(
      "vthb", std::string(VL3_SHARED_DATA) + "/amr/vtk_overlapping_amr/HierarchicalBoxDataset.v1.1.vthb --array TestX",
      "vthb");
}

// Effects across ranks: each rank reads its block with the ghost layers the effects need
// (gradient taps, the sample before for iso crossings and pre-integration), so shaded,
// clipped, jittered isosurfaces and pre-integrated scenes composite to the one-rank image.
TEST(MpiCli, EffectsRanksGiveTheSingleRankImage) {
  const std::string scene = test::temporaryPath("mpi_effects.json");
  // Marschner-Lobb at 2.5-voxel steps: with one ghost layer too few, pixels differ by 20/255.
  for (
      const char* effects :
      {R"("mode": "isosurface", "iso_value": 140, "shading": {"specular": 0.4}, "clip_planes": [{"point": [20, 20, 10], "normal": [1, 0.5, 0]}], "jitter": 5)",
       R"("shading": true, "pre_integrated": true)"}) {
    std::ofstream(scene) << R"({"input": "synthetic:marschner-lobb:48", "size": "80x80", "step": 2.5,
      "early_termination": 1, "effects": {)"
                         << effects << "}}";
    const std::string single = test::temporaryPath("effects_single.png");
    ASSERT_EQ(run(std::string(VL3_BINARY) + " render " + scene + " --out " + single).exitCode, 0) << effects;
    const auto expected = pixels(single);
    for (int ranks : {2, 4}) {
      const std::string out = test::temporaryPath("effects_mpi.png");
      std::filesystem::remove(out);
      const auto result = run(mpiexec(ranks) + VL3_BINARY + " render " + scene + " --out " + out);
      ASSERT_EQ(result.exitCode, 0) << ranks << ": " << result.err;
      const auto actual = pixels(out);
      int worst = 0, covered = 0;
      for (std::size_t i = 0; i < actual.size(); ++i) {
        worst = std::max(worst, std::abs(actual[i] - expected[i]));
        covered += expected[i] > 0;
      }
      EXPECT_GT(covered, 1000) << effects;
      EXPECT_LE(worst, 1) << ranks << " ranks: " << effects;  // float rounding may flip a last bit
    }
  }
}

// One OpenCL device per rank (here the ranks share PoCL's CPU device).
TEST(MpiCli, OpenclRanksGiveTheSingleRankImage) {
  std::string whyNot;
  const auto* entry = builtinRegistries().backends.find("opencl");
  if (!entry || !entry->available(whyNot)) {
    if (test::backendRequired("opencl")) FAIL() << "opencl required but unavailable: " << whyNot;
    GTEST_SKIP() << "opencl unavailable: " << whyNot;
  }
  const std::string single = test::temporaryPath("cl_single.png"), multi = test::temporaryPath("cl_multi.png");
  ASSERT_EQ(run(std::string(VL3_BINARY) + kScene + " --backend opencl --out " + single).exitCode, 0);
  const auto result = run(mpiexec(3) + VL3_BINARY + kScene + " --backend opencl --out " + multi);
  ASSERT_EQ(result.exitCode, 0) << result.err;
  const auto expected = pixels(single), actual = pixels(multi);
  int worst = 0;
  for (std::size_t i = 0; i < actual.size(); ++i) worst = std::max(worst, std::abs(actual[i] - expected[i]));
  EXPECT_LE(worst, 1);
}

// Compositors blending on the GL blend engine give the CPU's image (within 1/255).
TEST(MpiCli, GlBlendEngineGivesTheCpuImage) {
  if (!test::requireBackend("glsl")) GTEST_SKIP() << "glsl (and its blend engine) unavailable";
  for (const char* compositor : {"serial-direct-send", "parallel-direct-send", "binary-swap"}) {
    const std::string cpu = test::temporaryPath("blend_cpu.png"), gl = test::temporaryPath("blend_gl.png");
    const std::string timings = test::temporaryPath("blend_gl.timings.json");
    const std::string common = mpiexec(3) + VL3_BINARY + kScene + " --compositor " + compositor;
    ASSERT_EQ(run(common + " --out " + cpu).exitCode, 0);
    const auto result = run(common + " --blend-engine gl --out " + gl + " --timings " + timings);
    ASSERT_EQ(result.exitCode, 0) << result.err;
    const auto expected = pixels(cpu), actual = pixels(gl);
    int worst = 0;
    for (std::size_t i = 0; i < actual.size(); ++i) worst = std::max(worst, std::abs(actual[i] - expected[i]));
    EXPECT_LE(worst, 1) << compositor;
    const auto record = nlohmann::json::parse(readTextFile(timings));
    EXPECT_EQ(record["blend_engine"], "gl");
    EXPECT_GT(record["stages"]["composite-upload"].get<double>(), 0.0) << compositor;
    EXPECT_GT(record["stages"]["composite-readback"].get<double>(), 0.0) << compositor;
  }
}

TEST(MpiCli, FormatsThatCannotBeReadByRegionAreScatteredFromRankZero) {
  const std::string scene = std::string(" render --input ") + VL3_TEST_DATA +
                            "/blob_float_gzip.nrrd --size 64x64 --azimuth 70 --early-termination 1";
  const std::string single = test::temporaryPath("gzip_single.png"), multi = test::temporaryPath("gzip_multi.png");
  ASSERT_EQ(run(std::string(VL3_BINARY) + scene + " --out " + single).exitCode, 0);
  const auto result = run(mpiexec(3) + VL3_BINARY + scene + " --out " + multi);
  ASSERT_EQ(result.exitCode, 0) << result.err;
  const auto expected = pixels(single), actual = pixels(multi);
  int worst = 0, lit = 0;
  for (std::size_t i = 0; i < actual.size(); ++i) {
    worst = std::max(worst, std::abs(actual[i] - expected[i]));
    lit += i % 4 != 3 && expected[i] > 10;
  }
  EXPECT_LE(worst, 1);
  EXPECT_GT(lit, 300) << "the blob must be visible";
}

TEST(MpiCli, TimingsAreReducedOverRanks) {
  const std::string timings = test::temporaryPath("mpi_timings.json");
  const auto result = run(mpiexec(3) + VL3_BINARY + kScene + " --compositor radix-k --frames 2 --out " +
                          test::temporaryPath("t.png") + " --timings " + timings);
  ASSERT_EQ(result.exitCode, 0) << result.err;
  std::ifstream in(timings);
  std::string line;
  int frames = 0;
  while (std::getline(in, line)) {
    const auto record = nlohmann::json::parse(line);
    EXPECT_EQ(record["ranks"], 3);
    EXPECT_EQ(record["compositor"], "radix-k");
    for (const char* k : {"min", "mean", "max"}) EXPECT_TRUE(record["stages_across_ranks"][k].contains("network"));
    // One node: radix-k's one round of 3 reads every partial in place, and nothing is sent.
    EXPECT_TRUE(record["in_place"].get<bool>()) << record.dump();
    EXPECT_GT(record["counters"]["pixels_in_place"].get<double>(), 0.0);
    EXPECT_EQ(record["counters"]["bytes_sent"].get<double>(), 0.0);
    EXPECT_GE(record["stages"]["render"].get<double>(), record["stages_across_ranks"]["min"]["render"].get<double>());
    ++frames;
  }
  EXPECT_EQ(frames, 2);
}

// On one node the ranks read each other's partials where they lie (--shared-memory auto): in
// float32, the image messages give (--shared-memory off), and the record says which and why. A
// bad choice is refused by name.
TEST(MpiCli, InPlaceGivesTheImageMessagesGive) {
  for (const char* compositor : {"serial-direct-send", "parallel-direct-send", "binary-swap", "radix-k"})
    for (int ranks : {2, 3, 5}) {
      std::map<std::string, nlohmann::json> records;
      std::map<std::string, std::vector<std::uint8_t>> images;
      for (const std::string sharing : {"auto", "off"}) {
        const std::string out = test::temporaryPath("in_place_" + sharing + ".png"),
                          timings = test::temporaryPath("in_place_" + sharing + ".json");
        const auto result =
            run(mpiexec(ranks) + VL3_BINARY + kScene + " --compositor " + compositor +
                " --wire float32 --shared-memory " + sharing + " --out " + out + " --timings " + timings);
        ASSERT_EQ(result.exitCode, 0) << compositor << " " << ranks << " " << sharing << ": " << result.err;
        records[sharing] = nlohmann::json::parse(readTextFile(timings));
        images[sharing] = pixels(out);
      }
      EXPECT_EQ(images["auto"], images["off"]) << compositor << ", " << ranks << " ranks";
      EXPECT_TRUE(records["auto"]["in_place"].get<bool>()) << records["auto"].dump();
      EXPECT_GT(records["auto"]["counters"]["pixels_in_place"].get<double>(), 0.0);
      EXPECT_LT(records["auto"]["counters"]["bytes_sent"].get<double>(),
                records["off"]["counters"]["bytes_sent"].get<double>());
      EXPECT_FALSE(records["off"]["in_place"].get<bool>());
      EXPECT_EQ(records["off"]["in_place_why_not"], "--shared-memory off");
    }
  const auto bad =
      run(mpiexec(2) + VL3_BINARY + kScene + " --shared-memory maybe --out " + test::temporaryPath("b.png"));
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_NE(bad.err.find("--shared-memory"), std::string::npos) << bad.err;
}

TEST(MpiCli, AFailingRankEndsEveryRankQuicklyWithItsMessage) {
  for (const char* phase : {"load", "render", "composite"}) {
    const std::string out = test::temporaryPath("fail.png");
    std::filesystem::remove(out);
    const auto result = run(std::string("VL3_FAULT_RANK=2 VL3_FAULT_PHASE=") + phase + " " + mpiexec(4) + VL3_BINARY +
                            kScene + " --out " + out);
    EXPECT_NE(result.exitCode, 0) << phase;
    EXPECT_NE(result.exitCode, 124) << phase << ": timed out (hang)";
    EXPECT_NE(result.err.find("rank 2: injected fault in phase " + std::string(phase)), std::string::npos)
        << result.err;
    EXPECT_LT(result.seconds, 30.0) << phase;
    EXPECT_FALSE(std::filesystem::exists(out)) << phase;
  }
}

TEST(MpiCli, AnUnreadableFileIsReportedByRankZero) {
  const auto result = run(mpiexec(3) + VL3_BINARY + " render --input /nonexistent/volume.nhdr --out " +
                          test::temporaryPath("none.png"));
  EXPECT_EQ(result.exitCode, 1);
  EXPECT_NE(result.err.find("rank 0: /nonexistent/volume.nhdr: file not found"), std::string::npos) << result.err;
}

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t count = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++count;
  return count;
}

// Every rank parses the flags; rank 0 alone reports a bad one, naming the rank that has
// it (one line, not one per rank interleaved), and every rank exits with status 2 (a bad
// flag) or 1 (a bad value).
TEST(MpiCli, ABadFlagIsReportedOnceByRankZero) {
  const auto same = run(mpiexec(3) + VL3_BINARY + " render --input synthetic:field:24 --output x.png");
  EXPECT_EQ(same.exitCode, 2);
  EXPECT_EQ(occurrences(same.err, "vl3: error:"), 1u) << same.err;
  EXPECT_NE(same.err.find("vl3: error: rank 0: The following argument was not expected: --output"), std::string::npos)
      << same.err;
  const std::string good = std::string(VL3_BINARY) + " render --input synthetic:field:24 --size 32x32 --quiet --out " +
                           test::temporaryPath("flag.png");
  const auto mpmd = run(mpiexec(2) + good + " : -n 1 " + VL3_BINARY + " render --bogus");
  EXPECT_EQ(mpmd.exitCode, 2);
  EXPECT_EQ(occurrences(mpmd.err, "vl3: error:"), 1u) << mpmd.err;
  EXPECT_NE(mpmd.err.find("rank 2: The following argument was not expected: --bogus"), std::string::npos) << mpmd.err;
  const auto value = run(mpiexec(3) + VL3_BINARY + " render --input synthetic:field:24 --size 3x --out " +
                         test::temporaryPath("value.png"));
  EXPECT_EQ(value.exitCode, 1);
  EXPECT_EQ(occurrences(value.err, "vl3: error:"), 1u) << value.err;
  EXPECT_NE(value.err.find("rank 0: --size: expected WIDTHxHEIGHT"), std::string::npos) << value.err;
}

// The ranks check a scene as one process does (one validateScene for both drivers): the MPI path
// had accepted a zero --early-termination and a non-finite step.
TEST(MpiCli, ScenesAreValidatedAsInOneProcess) {
  for (const std::string flag : {"--early-termination 0", "--step nan"}) {
    const std::string args =
        " render --input synthetic:field:24 --size 32x32 " + flag + " --out " + test::temporaryPath("checked.png");
    const auto one = run(std::string(VL3_BINARY) + args);
    const auto ranks = run(mpiexec(2) + VL3_BINARY + args);
    EXPECT_EQ(one.exitCode, 1) << flag;
    EXPECT_EQ(ranks.exitCode, 1) << flag << ranks.err;
    const std::string what = flag.substr(0, flag.find(' ')) + ": ";
    EXPECT_NE(one.err.find("vl3: error: " + what), std::string::npos) << one.err;
    EXPECT_NE(ranks.err.find("vl3: error: rank 0: " + what), std::string::npos) << ranks.err;
    EXPECT_FALSE(std::filesystem::exists(test::temporaryPath("checked.png"))) << flag;
  }
}

// What every rank would print alike (info, the backend list) rank 0 prints once.
TEST(MpiCli, InfoAndTheBackendListArePrintedOnce) {
  const auto info = run(mpiexec(3) + VL3_BINARY + " info synthetic:field:16");
  EXPECT_EQ(info.exitCode, 0) << info.err;
  EXPECT_EQ(occurrences(info.out, "dims     16 x 16 x 16"), 1u) << info.out;
  const auto list = run(mpiexec(3) + VL3_BINARY + " --list-backends");
  EXPECT_EQ(list.exitCode, 0) << list.err;
  EXPECT_EQ(occurrences(list.out, "reference"),
            occurrences(run(std::string(VL3_BINARY) + " --list-backends").out, "reference"))
      << list.out;
}

TEST(MpiCli, BadRadixFactorsAreRefusedAtSetupByRankZero) {
  const auto result = run(mpiexec(4) + VL3_BINARY +
                          " render --input synthetic:field:24 --size 32x32 --compositor radix-k "
                          "--radix-k 3,2 --out " +
                          test::temporaryPath("k.png"));
  EXPECT_EQ(result.exitCode, 1) << "an agreed failure, not an abort";
  EXPECT_NE(result.err.find("rank 0: --radix-k: the factors multiply to 6 but there are 4 ranks"), std::string::npos)
      << result.err;
}

TEST(MpiCli, ASceneThatDiffersBetweenRanksIsDetected) {
  const std::string base =
      std::string(VL3_BINARY) + " render --input synthetic:field:24 --size 32x32 --out " + test::temporaryPath("d.png");
  const auto result = run(mpiexec(2) + base + " : -n 1 " + base + " --step 0.5");
  EXPECT_NE(result.exitCode, 0);
  EXPECT_NE(result.err.find("rank 2: its scene differs from rank 0's"), std::string::npos) << result.err;
}

// --compositor auto with a calibration runs the compositor the model predicts fastest,
// and the frame record says what was predicted beside what was measured.
TEST(MpiCli, AutoCompositorFollowsTheCalibratedModel) {
  const std::string folder = test::temporaryPath("auto-calibration");
  std::filesystem::remove_all(folder);
  ASSERT_EQ(
      run(std::string(VL3_BINARY) + " model calibrate --backends tbb --quick --no-network --out " + folder).exitCode,
      0);
  // Without mpiexec the render is fitted from plain processes, and the file says so; the
  // root's local-copy bandwidth is measured either way.
  const auto calibration = nlohmann::json::parse(readTextFile(folder + "/tbb.json"));
  EXPECT_GT(calibration["parameters"]["BW_LocalCopy"].get<double>(), 0.0) << calibration.dump();
  EXPECT_NE(calibration["notes"].dump().find("render fitted from plain processes"), std::string::npos)
      << calibration["notes"].dump();
  const std::string timings = test::temporaryPath("auto.json"), out = test::temporaryPath("auto.png");
  const auto result = run(mpiexec(4) + VL3_BINARY + kScene + " --backend tbb --compositor auto --calibration " +
                          folder + "/tbb.json --out " + out + " --timings " + timings);
  ASSERT_EQ(result.exitCode, 0) << result.err;
  const auto record = nlohmann::json::parse(readTextFile(timings));
  ASSERT_TRUE(record.contains("compositor_auto")) << record.dump();
  const auto& why = record["compositor_auto"];
  EXPECT_EQ(why["chosen"], record["compositor"]);
  double best = 1e300;
  std::string fastest;
  for (const auto& [name, total] : why["predicted_total"].items())
    if (total.get<double>() < best) best = total.get<double>(), fastest = name;
  EXPECT_EQ(fastest, record["compositor"].get<std::string>());
  EXPECT_EQ(why["predicted_total"].size(), 4u);
  // --compress unset: the calibration measured no link (--no-network), so this project's stands in.
  EXPECT_EQ(record["compress_weighed"]["link_from"], "default") << record.dump();
  EXPECT_EQ(record["compress_weighed"]["link_bytes_per_second"].get<double>(), kDefaultLinkBytesPerSecond);
  // With a measured link the runs weigh that one.
  auto measured = calibration;
  measured["parameters"]["BW_Node"] = 3e9;
  const std::string linked = folder + "/linked.json";
  std::ofstream(linked) << measured.dump();
  ASSERT_EQ(run(mpiexec(2) + VL3_BINARY + kScene + " --calibration " + linked + " --timings " + timings).exitCode, 0);
  const auto weighed = nlohmann::json::parse(readTextFile(timings))["compress_weighed"];
  EXPECT_EQ(weighed["link_from"], linked) << weighed.dump();
  EXPECT_EQ(weighed["link_bytes_per_second"].get<double>(), 3e9);
  // The dry run under the same mpiexec predicts for 4 ranks and renders nothing.
  std::filesystem::remove(out);
  const auto dry = run(mpiexec(4) + VL3_BINARY + kScene + " --backend tbb --dry-run --calibration " + folder +
                       "/tbb.json --out " + out);
  ASSERT_EQ(dry.exitCode, 0) << dry.err;
  EXPECT_NE(dry.out.find("4 rank(s)"), std::string::npos) << dry.out;
  EXPECT_NE(dry.out.find("memory per rank"), std::string::npos) << dry.out;
  EXPECT_FALSE(std::filesystem::exists(out)) << "a dry run renders nothing";
}

}  // namespace
}  // namespace vl3
