// The performance model: each equation against hand-computed values, predict() against
// the equations, the Tukey trends of the paper's section 5, and calibration recovery.
#include "vl3/model/model.hpp"

#include <gtest/gtest.h>

#include <random>

#include "test_support.hpp"
#include "vl3/error.hpp"
#include "vl3/model/model_calibration.hpp"
#include "vl3/pipeline/frame_loop.hpp"
#include "vl3/registry.hpp"

namespace vl3::model {
namespace {

// Round numbers so that every value below can be checked by hand.
Parameters handParameters() {
  Parameters m;
  m.BW_SystemBus = 1e9;
  m.Frag_GPU = 100;
  m.T_ProcessSample = 1e-8;
  m.BW_Node = 5e8;
  m.s = 1e-6;
  m.T_BlendImages = 2e-9;
  m.d_voxel = 1;
  m.d_pixel = 4;
  return m;
}

Problem handProblem() {
  Problem p;
  p.V_Total = 8e6;
  p.I_Output = 1e6;
  p.N = 4;
  p.Samples_Ray = 200;
  return p;
}

TEST(Model, PaperExampleOfIRank) {
  Problem p;
  p.I_Output = 4096.0 * 4096.0;
  p.N = 2;
  EXPECT_EQ(I_rank(p), 8388608.0);  // section 4.1: 4096 x 4096 / 2
}

TEST(Model, VolumeRenderingEquations) {
  const auto m = handParameters();
  const auto p = handProblem();
  EXPECT_DOUBLE_EQ(V_rank(p), 2e6);
  EXPECT_DOUBLE_EQ(T_LoadGPU(m, p), 2e-3);      // eq 3: 2e6 x 1 / 1e9
  EXPECT_DOUBLE_EQ(Render_Itr(m, p), 2500.0);   // 2.5e5 / 100
  EXPECT_DOUBLE_EQ(T_GPURender(m, p), 5e-3);    // eq 4: 2500 x 200 x 1e-8
  EXPECT_DOUBLE_EQ(T_ReadBackGPU(m, p), 1e-3);  // eq 5: 2.5e5 x 4 / 1e9
  EXPECT_DOUBLE_EQ(T_Render(m, p), 8e-3);       // eqs 2 and 6
}

TEST(Model, SerialDirectSendEquations) {
  const auto m = handParameters();
  const auto p = handProblem();
  EXPECT_DOUBLE_EQ(T_NetworkTransfer(m, p), 1e-6 + 6e-3);  // eq 8: s + 3 x 1e6 B / 5e8
  EXPECT_DOUBLE_EQ(T_LoadToGPU(m, p), 1e-3);               // eq 9
  EXPECT_DOUBLE_EQ(SerialC_Itr(m, p), 2500.0);
  EXPECT_DOUBLE_EQ(T_ReadBackfromGPU(m, p), 4e-3);                           // eq 10: 1e6 x 4 / 1e9
  EXPECT_DOUBLE_EQ(T_SerialGPUCompositing(m, p), 4 * (1e-3 + 4e-3 + 5e-6));  // eq 11
  // eq 12 as printed: the blend term outside N x [...].
  EXPECT_DOUBLE_EQ(T_SerialCompositing(m, p), 6.001e-3 + 4 * 5e-3 + 5e-6);
}

TEST(Model, ParallelDirectSendEquations) {
  const auto m = handParameters();
  const auto p = handProblem();
  EXPECT_DOUBLE_EQ(T_NetworkParallel(m, p), 3e-6 + 1.5e-3);  // eq 13
  EXPECT_DOUBLE_EQ(T_LoadToGPUParallel(m, p), 2.5e-4);       // eq 14
  EXPECT_DOUBLE_EQ(T_ReadBackfromGPUParallel(m, p), 1e-3);   // eq 15
  EXPECT_DOUBLE_EQ(ParallelC_Itr(m, p), 625.0);
  EXPECT_DOUBLE_EQ(T_ParallelCompositing(m, p), 1.503e-3 + 4 * (1.25e-3 + 1.25e-6));  // eq 16
  EXPECT_DOUBLE_EQ(T_Total(1.0, 2.0), 3.0);                                           // eq 1
}

TEST(Model, PredictWithoutRefinementsIsThePapersModel) {
  const auto m = handParameters();
  const auto p = handProblem();
  const auto serial = predict(m, p, "serial-direct-send", Refinements::none());
  EXPECT_DOUBLE_EQ(serial.volumeRendering(), T_Render(m, p));
  EXPECT_DOUBLE_EQ(serial.compositingNetwork() + serial.compositingRender(), T_SerialCompositing(m, p));
  EXPECT_DOUBLE_EQ(serial.total(), T_Render(m, p) + T_SerialCompositing(m, p));
  const auto parallel = predict(m, p, "parallel-direct-send", Refinements::none());
  EXPECT_NEAR(parallel.compositingNetwork() + parallel.compositingRender(), T_ParallelCompositing(m, p), 1e-15);
  // Eq 11's placement of the blend term, as a refinement.
  Refinements perImage;
  perImage.serialBlendPerImage = true;
  EXPECT_DOUBLE_EQ(predict(m, p, "serial-direct-send", perImage).blend, 4 * 2500 * 2e-9);
}

TEST(Model, RefinementsChangeOnlyTheirTerms) {
  auto m = handParameters();
  auto p = handProblem();
  // Binary swap at N = 4: two rounds of one half-region message each, then the gather.
  const auto swap = predict(m, p, "binary-swap", Refinements::none());
  const double half = I_rank(p) / 2 * m.d_pixel, quarter = half / 2, strip = p.I_Output / 4 * m.d_pixel;
  EXPECT_NEAR(swap.network, (m.s + half / m.BW_Node) + (m.s + quarter / m.BW_Node) + 3 * (m.s + strip / m.BW_Node),
              1e-15);
  EXPECT_DOUBLE_EQ(predict(m, p, "radix-k", Refinements::none()).render, swap.render);
  // Shared cores: 4 ranks of 100 lanes on 100 cores run 4 times slower.
  m.cores = 100;
  p.ranksPerNode = 4;
  Refinements shared;
  shared.sharedCores = true;
  EXPECT_DOUBLE_EQ(predict(m, p, "parallel-direct-send", shared).render, 4 * T_GPURender(m, p));
  // Active pixels with runs, no rectangles, at a measured ratio of a quarter: a quarter of the bytes.
  p.runs = true;
  p.runsRatio = 0.25;
  Refinements active;
  active.activePixels = true;
  const auto compressed = predict(m, p, "serial-direct-send", active);
  EXPECT_NEAR(compressed.network - m.s, 0.25 * (T_NetworkTransfer(m, p) - m.s), 1e-15);
  EXPECT_THROW(predict(m, p, "tree", Refinements::none()), Error);
  EXPECT_THROW(Refinements::parse("footprint,bogus"), Error);
  EXPECT_TRUE(Refinements::parse("footprint,gather").gatherToRoot);
}

TEST(Model, MeasuredCurveInterpolatesAndExtends) {
  MeasuredCurve curve;
  curve.bytes = {100, 1000};
  curve.seconds = {1e-6, 10e-6};
  EXPECT_DOUBLE_EQ(curve.secondsAt(550), 5.5e-6);
  EXPECT_DOUBLE_EQ(curve.secondsAt(1900), 19e-6);  // the last bandwidth continues
  EXPECT_DOUBLE_EQ(curve.secondsAt(10), 1e-6);     // latency-bound below the first size
}

TEST(Model, BlockFootprintsCoverTheVolumeOnce) {
  Geometry g;
  g.dims = Index3(64);
  const Camera camera = orbitCamera(g, 30, 20, 1.0, Projection::Orthographic);
  Problem one, eight;
  one.N = 1;
  eight.N = 8;
  measureBlockFootprints(one, g, camera, 256, 256, 1.0);
  measureBlockFootprints(eight, g, camera, 256, 256, 1.0);
  double samples = 0, pixels = 0;
  for (int r = 0; r < 8; ++r) {
    samples += eight.samplesPerRank[static_cast<std::size_t>(r)];
    pixels += eight.footprints[static_cast<std::size_t>(r)];
  }
  // Blocks split the rays' chords, so samples add up; footprints overlap, so they exceed one.
  EXPECT_NEAR(samples, one.samplesPerRank[0], 1e-6 * samples);
  EXPECT_GT(pixels, one.footprints[0]);
  EXPECT_LT(one.footprints[0], 256.0 * 256.0);
}

// Each block's rectangle holds its footprint and lies in the frame; in the middle of a
// perspective view of eight blocks, none covers the whole frame.
TEST(Model, BlockRectanglesHoldTheirFootprints) {
  Geometry g;
  g.dims = Index3(64);
  Problem p;
  p.N = 8;
  measureBlockFootprints(p, g, orbitCamera(g, 30, 20, 1.0), 300, 200, 1.0);
  ASSERT_EQ(p.activeRects.size(), 8u);
  EXPECT_EQ(p.width, 300);
  EXPECT_EQ(p.height, 200);
  EXPECT_EQ(p.order.size(), 8u);
  for (int r = 0; r < 8; ++r) {
    const PixelRect& rect = p.activeRects[static_cast<std::size_t>(r)];
    EXPECT_EQ(intersect(rect, {0, 0, 300, 200}), rect) << "rank " << r;
    EXPECT_GE(static_cast<double>(pixelsIn(rect)), p.footprints[static_cast<std::size_t>(r)]) << "rank " << r;
    EXPECT_LT(pixelsIn(rect), 300u * 200u) << "rank " << r;
  }
}

// Active rectangles: rank 1's block covers a 50 x 10 corner, rank 0's the whole frame. Parallel
// direct-send then moves rank 1's corner to rank 0 (rows 0-49) and rank 0's rows 50-99 to rank 1,
// the larger on the critical path, and the gather brings rank 1's strip, which rank 0 filled.
TEST(Model, ActiveRectanglesDecideTheBytesOnTheCriticalPath) {
  const auto m = handParameters();
  Problem p;
  p.N = 2;
  p.I_Output = 100 * 100;
  p.width = p.height = 100;
  p.activeRects = {{0, 0, 100, 100}, {0, 0, 50, 10}};
  p.footprints = {100 * 100, 50 * 10};
  Refinements r;
  r.activePixels = r.footprint = r.gatherToRoot = true;
  const auto planned = plannedTraffic(p, "parallel-direct-send");
  EXPECT_EQ(planned.rounds.front(), (std::vector<double>{500, 5000}));
  EXPECT_EQ(planned.gather, 5000);
  EXPECT_DOUBLE_EQ(criticalPathMessages(m, p, "parallel-direct-send", r).bytes, (5000 + 5000) * m.d_pixel);
  // In place nothing travels: rank 1's final rows are copied by rank 0 from where they lie.
  p.inPlace = true;
  const auto inPlace = plannedTraffic(p, "parallel-direct-send");
  EXPECT_EQ(inPlace.rounds.front(), (std::vector<double>{0, 0}));
  EXPECT_EQ(inPlace.gather, 0);
  EXPECT_EQ(inPlace.inPlaceGather, 5000);
  EXPECT_DOUBLE_EQ(criticalPathMessages(m, p, "parallel-direct-send", r).bytes, 0.0);
  EXPECT_DOUBLE_EQ(criticalPathMessages(m, p, "serial-direct-send", r).bytes, 0.0);
  p.inPlace = false;
  // Serial direct-send brings rank 1's corner alone; half a float32's bytes in half.
  p.wireScale = 0.5;
  EXPECT_DOUBLE_EQ(criticalPathMessages(m, p, "serial-direct-send", r).bytes, 500 * m.d_pixel * 0.5);
  // With runs, only the covered share travels: the footprints over their rectangles, here all;
  // then the ratio a run measured, where it has one.
  p.runs = true;
  EXPECT_DOUBLE_EQ(criticalPathMessages(m, p, "serial-direct-send", r).bytes, 500 * m.d_pixel * 0.5);
  p.footprints[1] = 250;  // (10000 + 250) of (10000 + 500) covered
  EXPECT_DOUBLE_EQ(criticalPathMessages(m, p, "serial-direct-send", r).bytes, 500 * m.d_pixel * 0.5 * 10250 / 10500);
  p.runsRatio = 0.5;
  EXPECT_DOUBLE_EQ(criticalPathMessages(m, p, "serial-direct-send", r).bytes, 500 * m.d_pixel * 0.5 * 0.5);
  p.runsRatio = 0;
  p.footprints[1] = 500;
  // Binary swap at 3 ranks folds the back of the first pair into its front.
  p.N = 3;
  p.activeRects.push_back({10, 10, 20, 30});
  p.footprints.push_back(200);
  p.order = {2, 1, 0};
  EXPECT_EQ(plannedTraffic(p, "binary-swap").fold, (std::vector<double>{0, 0, 500}));
  p.order = {1, 2};
  EXPECT_THROW(predict(m, p, "binary-swap", r), Error);
}

// --compress left unset: runs where the transparent share of the rectangles saves more at the
// calibrated link than the encoder costs; the link is the exchange fit nearest the rank count.
TEST(Model, RunsArePredictedWhereTheyPay) {
  Parameters m = handParameters();
  m.BW_Node = 0;
  EXPECT_EQ(linkBytesPerSecond(m, 4), 0.0);  // not measured
  m.BW_Node = 2e9;
  EXPECT_EQ(linkBytesPerSecond(m, 4), 2e9);
  m.exchanges = {{2, 1e-6, 3e9, "", 0}, {8, 1e-6, 1e9, "", 0}, {4, 1e-6, 7e9, "radix-k", 0}};
  EXPECT_EQ(linkBytesPerSecond(m, 4), 3e9);  // log2 distance ties: the first; radix-k's own is not shared
  EXPECT_EQ(linkBytesPerSecond(m, 6), 1e9);
  Problem p;
  p.N = 2;
  p.width = p.height = 100;
  p.activeRects = {{0, 0, 100, 100}, {0, 0, 100, 100}};
  p.footprints = {1000, 1000};  // a tenth covered: 16 B x 0.9 / 1 GB/s saves 14 ns a pixel
  m.exchanges.clear();
  m.BW_Node = 1e9;
  EXPECT_TRUE(predictedRuns(m, p, std::nullopt, WireFormat::Float32));
  EXPECT_TRUE(predictedRuns(m, p, std::nullopt, WireFormat::Byte));  // 4 B x 0.9: 3.6 ns, still more than 1 ns
  m.BW_Node = 14e9;
  EXPECT_FALSE(predictedRuns(m, p, std::nullopt, WireFormat::Byte));  // at 14 GB/s: 0.26 ns
  m.BW_Node = 1e9;
  p.footprints = {9990, 9990};
  EXPECT_FALSE(predictedRuns(m, p, std::nullopt, WireFormat::Float32));
  p.runsRatio = 0.1;  // the footprints cover all, but runs measured a tenth: the data decides
  EXPECT_TRUE(predictedRuns(m, p, std::nullopt, WireFormat::Float32));
  p.runsRatio = 0;
  EXPECT_TRUE(predictedRuns(m, p, true, WireFormat::Float32));
  p.footprints = {1000, 1000};
  EXPECT_FALSE(predictedRuns(m, p, false, WireFormat::Float32));
}

// The compression ratio as runs measured it: the records' runs bytes over the same pixels raw,
// summed over the frames from `first` (the warm-up ones left out); none without runs.
TEST(Model, RunsRatioIsWhatTheRecordsRunsMeasured) {
  const auto record = [](double runs, double raw) {
    return nlohmann::json{{"counters", {{"runs_bytes", runs}, {"runs_raw_bytes", raw}, {"pixels_sent", 9.0}}}};
  };
  const std::vector<nlohmann::json> records{record(900, 1000), record(100, 1000), record(300, 1000)};
  EXPECT_DOUBLE_EQ(measuredRunsRatio(records), 1300.0 / 3000);
  EXPECT_DOUBLE_EQ(measuredRunsRatio(records, 1), 400.0 / 2000);
  EXPECT_EQ(measuredRunsRatio(records, 3), 0.0);
  EXPECT_EQ(measuredRunsRatio({nlohmann::json{{"counters", {{"pixels_sent", 9.0}}}}, nlohmann::json::object()}), 0.0);
}

// Paper section 5.1: serial direct-send's total flattens or rises at large N; parallel
// direct-send is far faster at 128 GPUs (the paper: almost an order of magnitude).
TEST(Model, TukeyStrongScalingTrends) {
  const auto m = tukey().parameters;
  auto problem = [](int n) {
    Problem p;
    p.V_Total = 2048.0 * 2048.0 * 2048.0;
    p.I_Output = 2048.0 * 2048.0;
    p.N = n;
    p.Samples_Ray = std::cbrt(p.V_Total / n);
    return p;
  };
  const auto serial = [&](int n) { return predict(m, problem(n), "serial-direct-send", Refinements::none()); };
  const auto parallel = [&](int n) { return predict(m, problem(n), "parallel-direct-send", Refinements::none()); };
  EXPECT_GT(serial(128).total(), 0.9 * serial(64).total());
  EXPECT_LT(serial(16).total(), serial(1).total());
  EXPECT_GT(serial(128).total() / parallel(128).total(), 5.0);
  for (int n = 2; n <= 128; n *= 2) EXPECT_LT(parallel(n).total(), parallel(n / 2).total());
  // Volume rendering falls with N in both; the same for both compositors.
  EXPECT_DOUBLE_EQ(serial(128).volumeRendering(), parallel(128).volumeRendering());
}

// Paper section 5.2: 512^3 and 512^2 per GPU. Volume rendering stays flat, compositing
// network time grows with N, and compositing (network and its render) takes over the
// frame at large N, the total rising. (docs/model.md: why the printed equations make
// the composite readback, not the network, the largest term.)
TEST(Model, TukeyWeakScalingTrends) {
  const auto m = tukey().parameters;
  auto problem = [](int n) {
    Problem p;
    p.V_Total = n * 512.0 * 512.0 * 512.0;
    p.I_Output = n * 512.0 * 512.0;
    p.N = n;
    p.Samples_Ray = 512;
    return p;
  };
  for (const char* compositor : {"serial-direct-send", "parallel-direct-send"}) {
    const auto at = [&](int n) { return predict(m, problem(n), compositor, Refinements::none()); };
    EXPECT_NEAR(at(128).volumeRendering(), at(1).volumeRendering(), 1e-9) << compositor;
    for (int n = 4; n <= 128; n *= 2) EXPECT_GT(at(n).network, at(n / 2).network) << compositor;
    EXPECT_GT(at(128).total(), at(1).total()) << compositor;
  }
  const auto serial128 = predict(m, problem(128), "serial-direct-send", Refinements::none());
  EXPECT_GT(serial128.compositingNetwork() + serial128.compositingRender(), serial128.volumeRendering());
}

// Timings generated by the model with 3% noise; the fit must find the parameters.
TEST(Model, CalibrationRecoversKnownParameters) {
  Parameters truth;
  truth.BW_SystemBus = 2e9;
  truth.T_ProcessSample = 3e-8;
  truth.BW_Readback = 4e9;
  truth.T_BlendImages = 5e-9;
  truth.s = 2e-5;
  truth.BW_Node = 1e9;
  truth.d_pixel = 16;
  const double lanes = 4;
  std::mt19937 random(7);
  std::uniform_real_distribution<double> noise(0.97, 1.03);
  std::vector<nlohmann::json> records;
  for (int ranks : {1, 2, 4, 8})
    for (int side : {64, 128, 256})
      for (int image : {128, 256, 512}) {
        const double pixels = double(image) * image, voxels = std::pow(double(side), 3);
        const double samples = pixels * side;
        Problem onFrames;  // the critical path as the model counts it for these records
        onFrames.N = ranks;
        onFrames.I_Output = pixels;
        onFrames.footprints.assign(static_cast<std::size_t>(ranks), pixels);
        Refinements fullFrames;
        fullFrames.footprint = fullFrames.gatherToRoot = true;
        const auto path = criticalPathMessages(truth, onFrames, "parallel-direct-send", fullFrames);
        const double blended = blendedPixelsPerRank("parallel-direct-send", ranks, pixels);
        nlohmann::json r = {{"ranks", ranks},
                            {"image", {image, image}},
                            {"volume", {side, side, side}},
                            {"voxel_bytes", 1},
                            {"compositor", "parallel-direct-send"}};
        r["counters"] = {{"samples", samples}};
        r["stages"] = {{"upload", voxels / ranks / truth.BW_SystemBus * noise(random)},
                       {"render", samples / ranks / lanes * truth.T_ProcessSample * noise(random)},
                       {"readback", pixels * truth.d_pixel / truth.BW_Readback * noise(random)},
                       {"blend", blended / lanes * truth.T_BlendImages * noise(random)},
                       {"network", (path.count * truth.s + path.bytes / truth.BW_Node) * noise(random)}};
        records.push_back(r);
      }
  Calibration start;
  start.parameters.d_pixel = 16;
  const auto fitted = fitFromRecords(records, lanes, start).parameters;
  EXPECT_NEAR(fitted.BW_SystemBus / truth.BW_SystemBus, 1.0, 0.02);
  EXPECT_NEAR(fitted.T_ProcessSample / truth.T_ProcessSample, 1.0, 0.02);
  EXPECT_NEAR(fitted.BW_Readback / truth.BW_Readback, 1.0, 0.02);
  EXPECT_NEAR(fitted.T_BlendImages / truth.T_BlendImages, 1.0, 0.02);
  EXPECT_NEAR(fitted.BW_Node / truth.BW_Node, 1.0, 0.05);
  EXPECT_NEAR(fitted.s / truth.s, 1.0, 0.10);
  EXPECT_EQ(fitted.Frag_GPU, lanes);
}

// Records composited in place sent no bytes: they measure no link, so the fit leaves the one it
// started from rather than failing or making one up.
TEST(Model, InPlaceRecordsLeaveTheLinkUnfitted) {
  Scene scene;
  scene.width = scene.height = 64;
  Geometry geometry;
  geometry.dims = Index3(32, 32, 32);
  const Camera camera = orbitCamera(geometry, 30, 20, 1.0);
  std::vector<nlohmann::json> records;
  for (int ranks : {2, 4, 8}) {
    auto r = frameRecord(scene, geometry, camera, VoxelType::UInt8, "tbb", 2, ranks, StageTimer{});
    r["compositor"] = "parallel-direct-send";
    r["wire"] = "float32";
    r["in_place"] = true;
    r["stages"] = {{"network", 1e-5 * ranks}};
    records.push_back(r);
  }
  Calibration start;
  start.parameters.BW_Node = 3e9;
  start.parameters.d_pixel = 16;
  const auto fitted = fitFromRecords(records, 1, start);
  EXPECT_EQ(fitted.parameters.BW_Node, 3e9);
  EXPECT_FALSE(fitted.fits.contains("s,BW_Node")) << fitted.fits.dump();
}

// frame-overhead: render times with a fixed cost, a cost per pixel and one per voxel give
// each term and the slope, and the refinement adds them to each rank's render. A volume
// that never changes size leaves the voxel term out rather than making it up.
TEST(Model, FrameOverheadSeparatesTheFixedCost) {
  auto renderSeconds = [](double samples, int side, int volume) {
    return 2e-3 + samples / 2 * 1e-8 + side * side / 2 * 3e-9 + std::pow(volume, 3.0) / 2 * 4e-10;
  };
  std::vector<nlohmann::json> records;
  for (double samples : {1e5, 1e6, 4e6, 1e7})
    for (int side : {64, 256})
      for (int volume : {16, 128})
        records.push_back({{"ranks", 1},
                           {"image", {side, side}},
                           {"volume", {volume, volume, volume}},
                           {"counters", {{"samples", samples}}},
                           {"stages", {{"render", renderSeconds(samples, side, volume)}}}});
  const auto m = fitFromRecords(records, 2, Calibration{}).parameters;
  EXPECT_NEAR(m.T_RenderFixed, 2e-3, 1e-9);
  EXPECT_NEAR(m.T_ProcessSampleMarginal, 1e-8, 1e-14);
  EXPECT_NEAR(m.T_PixelMarginal, 3e-9, 1e-14);
  EXPECT_NEAR(m.T_VoxelMarginal, 4e-10, 1e-15);
  EXPECT_GT(m.T_ProcessSample, 1e-8) << "without the intercept the slope absorbs the fixed cost";
  Problem p;
  p.I_Output = 1e4;
  p.Samples_Ray = 100;
  p.V_Total = 1e6;
  Refinements overhead;
  overhead.frameOverhead = true;
  EXPECT_NEAR(predict(m, p, "serial-direct-send", overhead).render,
              2e-3 + 1e6 / 2 * 1e-8 + 1e4 / 2 * 3e-9 + 1e6 / 2 * 4e-10, 1e-12);
  std::vector<nlohmann::json> oneVolume;
  for (const auto& r : records)
    if (r["volume"][0] == 16) oneVolume.push_back(r);
  const auto without = fitFromRecords(oneVolume, 2, Calibration{}).parameters;
  EXPECT_EQ(without.T_VoxelMarginal, 0.0);
  EXPECT_NEAR(without.T_PixelMarginal, 3e-9, 1e-14);
}

// exchange: messages cost what the compositing exchange measured at the nearest rank count.
TEST(Model, ExchangeUsesTheFitAtTheNearestRankCount) {
  auto m = handParameters();
  m.exchanges = {{2, 1e-5, 2e9, ""}, {8, 3e-4, 4e8, ""}};
  auto p = handProblem();
  p.ranksPerNode = 7;  // nearest measured: 8
  Refinements exchange;
  exchange.exchange = true;
  const double strip = I_rank(p) * m.d_pixel / p.N;
  EXPECT_DOUBLE_EQ(predict(m, p, "parallel-direct-send", exchange).network, (p.N - 1) * (3e-4 + strip / 4e8));
  p.ranksPerNode = 1;  // one rank per node: the paper's terms
  EXPECT_DOUBLE_EQ(predict(m, p, "parallel-direct-send", exchange).network, T_NetworkParallel(m, p));
  // A compositor with fits of its own uses them; the others keep the shared ones.
  m.exchanges.push_back({8, 5e-4, 1e9, "binary-swap"});
  p.ranksPerNode = 7;
  // N = 2: one exchange of half of I_rank, then the gather of a strip of I_Output / 2.
  p.N = 2;
  const double half = I_rank(p) * m.d_pixel / 2, gathered = p.I_Output * m.d_pixel / 2;
  EXPECT_DOUBLE_EQ(predict(m, p, "binary-swap", exchange).network, 2 * 5e-4 + (half + gathered) / 1e9);
  EXPECT_DOUBLE_EQ(predict(m, p, "radix-k", exchange).network, 2 * 3e-4 + (half + gathered) / 4e8);
  // At 2 ranks per node the nearest shared fit is at 2, nearer than binary swap's own at 8:
  // the shared one serves (at 2 ranks every exchanging compositor sends the same).
  p.ranksPerNode = 2;
  EXPECT_DOUBLE_EQ(predict(m, p, "binary-swap", exchange).network, 2 * 1e-5 + (half + gathered) / 2e9);
  Calibration c;
  c.parameters = m;
  const auto back = calibrationFromJson(toJson(c), "x.json").parameters.exchanges;
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[2].compositor, "binary-swap");
  EXPECT_EQ(back[0].compositor, "");
}

// serial-gather: serial direct-send's root receives each image at the latency and
// bandwidth fitted from serial runs at the nearest rank count.
TEST(Model, SerialGatherUsesItsMeasuredRuns) {
  auto m = handParameters();
  m.gathers = {{2, 1e-5, 2e9, ""}, {8, 2e-4, 3e9, ""}};
  auto p = handProblem();  // N = 4
  p.ranksPerNode = 6;      // nearest measured in log2: 8
  Refinements gather;
  gather.serialGather = true;
  const double image = I_rank(p) * m.d_pixel;
  EXPECT_DOUBLE_EQ(predict(m, p, "serial-direct-send", gather).network, 2e-4 + 3 * image / 3e9);
  p.ranksPerNode = 1;  // one rank per node: the paper's eq. 8
  EXPECT_DOUBLE_EQ(predict(m, p, "serial-direct-send", gather).network, T_NetworkTransfer(m, p));
  Calibration c;
  c.parameters = m;
  EXPECT_EQ(calibrationFromJson(toJson(c), "x.json").parameters.gathers.size(), 2u);
}

// first-layer-copy: k layers cost one copy of the first and k - 1 blends; by hand with
// T_BlendImages 2e-9 and T_BlendCopy 1e-9 per pixel per lane, on 100 lanes, for images of
// I_rank pixels (the paper's I_Output / N without the footprint refinement).
TEST(Model, FirstLayerCopyChargesTheFirstLayerAsACopy) {
  auto m = handParameters();
  m.T_BlendCopy = 1e-9;
  auto p = handProblem();  // N = 4
  Refinements copy;
  copy.firstLayerCopy = true;
  copy.serialBlendPerImage = true;
  const double perPixelBlend = 2e-9 / 100, perPixelCopy = 1e-9 / 100;
  // Parallel direct-send: a strip of I_rank / 4 = 62500 pixels from 4 layers.
  EXPECT_DOUBLE_EQ(predict(m, p, "parallel-direct-send", copy).blend, 62500 * (perPixelCopy + 3 * perPixelBlend));
  // Serial direct-send: the root's 4 images of 2.5e5 pixels.
  EXPECT_DOUBLE_EQ(predict(m, p, "serial-direct-send", copy).blend, 2.5e5 * (perPixelCopy + 3 * perPixelBlend));
  // Binary swap on 3 ranks: the fold (2 layers of the image), then one round of 2 layers
  // of half of it.
  p.N = 3;
  const double image = I_rank(p);
  EXPECT_DOUBLE_EQ(predict(m, p, "binary-swap", copy).blend,
                   image * (perPixelCopy + perPixelBlend) + image / 2 * (perPixelCopy + perPixelBlend));
  // Without the refinement, or without a measured T_BlendCopy, each layer is a blend.
  copy.firstLayerCopy = false;
  EXPECT_DOUBLE_EQ(predict(m, p, "binary-swap", copy).blend, 2 * image * perPixelBlend + image * perPixelBlend);
  copy.firstLayerCopy = true;
  m.T_BlendCopy = 0;
  EXPECT_DOUBLE_EQ(predict(m, p, "binary-swap", copy).blend, 2 * image * perPixelBlend + image * perPixelBlend);
  // The pixels the calibration counts as copied are the same ones.
  EXPECT_DOUBLE_EQ(copiedPixelsPerRank("parallel-direct-send", 4, 1e6), 2.5e5);
  EXPECT_DOUBLE_EQ(copiedPixelsPerRank("serial-direct-send", 4, 1e6), 1e6);
  EXPECT_DOUBLE_EQ(copiedPixelsPerRank("binary-swap", 3, 1e6), 1.5e6);
  EXPECT_DOUBLE_EQ(copiedPixelsPerRank("binary-swap", 8, 1e6), 5e5 + 2.5e5 + 1.25e5);
  EXPECT_DOUBLE_EQ(copiedPixelsPerRank("binary-swap", 1, 1e6), 0.0);  // a lone image is kept as it is
}

// shared-blend: the blend at the slowdown measured in compositing at the nearest rank
// count (serial direct-send's from its own runs), and recovered from such records.
TEST(Model, SharedBlendUsesTheFactorMeasuredAtTheRankCount) {
  auto m = handParameters();
  m.exchanges = {{2, 1e-5, 2e9, "", 1.2}, {8, 3e-4, 4e8, "", 1.5}};
  m.gathers = {{8, 2e-4, 3e9, "", 1.1}};
  auto p = handProblem();  // N = 4
  p.ranksPerNode = 8;
  Refinements shared;
  shared.sharedBlend = true;
  const double alone = predict(m, p, "parallel-direct-send", Refinements{}).blend;
  EXPECT_DOUBLE_EQ(predict(m, p, "parallel-direct-send", shared).blend, 1.5 * alone);
  EXPECT_DOUBLE_EQ(predict(m, p, "radix-k", shared).blend, 1.5 * predict(m, p, "radix-k", Refinements{}).blend);
  shared.serialBlendPerImage = true;
  Refinements perImage;
  perImage.serialBlendPerImage = true;
  EXPECT_DOUBLE_EQ(predict(m, p, "serial-direct-send", shared).blend,
                   1.1 * predict(m, p, "serial-direct-send", perImage).blend);
  p.ranksPerNode = 1;  // no measurement at one rank: the blend engine alone
  EXPECT_DOUBLE_EQ(predict(m, p, "parallel-direct-send", shared).blend, alone);

  // Records whose blends took 1.3 times the engine's time alone, with noise.
  std::mt19937 random(7);
  std::normal_distribution<double> noise(1.0, 0.03);
  std::vector<nlohmann::json> records;
  for (const int side : {128, 256, 512})
    for (int frame = 0; frame < 6; ++frame) {
      const double pixels = double(side) * side;
      const double engine = blendedPixelsPerRank("parallel-direct-send", 4, pixels) * 1e-9 +
                            copiedPixelsPerRank("parallel-direct-send", 4, pixels) * 4e-10;
      records.push_back({{"ranks", 4},
                         {"compositor", "parallel-direct-send"},
                         {"image", {side, side}},
                         {"stages", {{"blend", 1.3 * engine * noise(random)}}}});
    }
  Parameters engine;  // the blend engine on its one lane
  engine.T_BlendImages = 1e-9;
  engine.T_BlendCopy = 4e-10;
  EXPECT_NEAR(blendFactorOf(records, engine), 1.3, 0.03);
  EXPECT_EQ(blendFactorOf({}, engine), 0.0);
  Calibration c;
  c.parameters = m;
  c.parameters.T_BlendCopy = 4e-10;
  const auto back = calibrationFromJson(toJson(c), "x.json").parameters;
  EXPECT_EQ(back.exchanges[1].blendFactor, 1.5);
  EXPECT_EQ(back.gathers[0].blendFactor, 1.1);
  EXPECT_EQ(back.T_BlendCopy, 4e-10);
}

// copy-curve: the root's copy of its own image and the blend engine's first-layer copy cost
// what the curves measured at that size (linear between points), not one bandwidth.
TEST(Model, CopyCurveChargesTheCopiesMeasuredAtTheirSize) {
  auto m = handParameters();
  m.BW_LocalCopy = 4e9;
  m.T_BlendCopy = 1e-9;
  m.localCopyCurve = {{0, 1e6, 1e7}, {0, 5e-5, 8e-4}};
  m.firstLayerCurve = {{0, 1e6, 1e7}, {0, 1e-4, 1e-3}};
  auto p = handProblem();
  p.N = 1;  // the whole image of 1e6 pixels, 4e6 bytes
  Refinements linear;
  linear.packing = linear.gatherToRoot = linear.firstLayerCopy = true;
  Refinements curve = linear;
  curve.copyCurve = true;
  EXPECT_DOUBLE_EQ(predict(m, p, "parallel-direct-send", linear).network, 4e6 / 4e9);
  EXPECT_DOUBLE_EQ(predict(m, p, "parallel-direct-send", curve).network, 5e-5 + 3e6 / 9e6 * 7.5e-4);
  EXPECT_DOUBLE_EQ(predict(m, p, "parallel-direct-send", linear).blend, 1e6 / 100 * 1e-9);
  EXPECT_DOUBLE_EQ(predict(m, p, "parallel-direct-send", curve).blend, 1e-4 + 3e6 / 9e6 * 9e-4);
  // Four ranks: a strip of 62500 pixels (2.5e5 bytes) copied first, three blended under it.
  p.N = 4;
  EXPECT_DOUBLE_EQ(predict(m, p, "parallel-direct-send", curve).blend, 2.5e5 / 1e6 * 1e-4 + 3 * 62500 * 2e-9 / 100);
  // Without a measured curve the bandwidth stands in.
  auto unmeasured = m;
  unmeasured.localCopyCurve = unmeasured.firstLayerCurve = {};
  EXPECT_DOUBLE_EQ(localCopySeconds(unmeasured, 4e6, true), 4e6 / 4e9);
  EXPECT_DOUBLE_EQ(firstLayerCopySeconds(unmeasured, 1e6, true), 1e6 / 100 * 1e-9);

  // The shared-blend factor is taken against the same copy cost.
  Parameters engine;
  engine.T_BlendImages = 1e-9;
  engine.firstLayerCurve = m.firstLayerCurve;
  std::vector<nlohmann::json> records;
  for (const int side : {128, 256, 512}) {
    const double pixels = double(side) * side;
    const double alone = blendedPixelsPerRank("radix-k", 4, pixels) * 1e-9 +
                         engine.firstLayerCurve.secondsAt(copiedPixelsPerRank("radix-k", 4, pixels) * 4);
    records.push_back(
        {{"ranks", 4}, {"compositor", "radix-k"}, {"image", {side, side}}, {"stages", {{"blend", 1.25 * alone}}}});
  }
  EXPECT_DOUBLE_EQ(blendFactorOf(records, engine), 1.25);

  // Both curves travel in the calibration file; a curve whose sizes do not increase is refused.
  Calibration c;
  c.parameters = m;
  const auto back = calibrationFromJson(toJson(c), "x.json").parameters;
  EXPECT_EQ(back.localCopyCurve.seconds, m.localCopyCurve.seconds);
  EXPECT_EQ(back.firstLayerCurve.bytes, m.firstLayerCurve.bytes);
  auto json = toJson(c);
  json["parameters"]["first_layer_curve"]["bytes"] = {0, 1e7, 1e6};
  EXPECT_THROW(calibrationFromJson(json, "x.json"), Error);
  EXPECT_TRUE(Refinements::parse("copy-curve").copyCurve);
}

// The critical path of each compositor's network stage, counted by hand: the root
// exchanges, then receives every other rank's strip and copies its own.
TEST(Model, CriticalPathCountsTheRootsMessages) {
  const auto m = handParameters();
  auto p = handProblem();  // N = 4
  p.footprints.assign(4, p.I_Output);
  Refinements fullFrames;
  fullFrames.footprint = fullFrames.gatherToRoot = true;
  const double image = p.I_Output * m.d_pixel, strip = image / 4;
  auto direct = criticalPathMessages(m, p, "parallel-direct-send", fullFrames);
  EXPECT_DOUBLE_EQ(direct.count, 6);  // 3 strips exchanged, 3 gathered
  EXPECT_DOUBLE_EQ(direct.bytes, 6 * strip);
  EXPECT_DOUBLE_EQ(direct.localBytes, strip);
  const auto swap = criticalPathMessages(m, p, "binary-swap", fullFrames);
  EXPECT_DOUBLE_EQ(swap.count, 2 + 3);  // a half, a quarter, then the gather
  EXPECT_DOUBLE_EQ(swap.bytes, image / 2 + image / 4 + 3 * strip);
  const auto serial = criticalPathMessages(m, p, "serial-direct-send", fullFrames);
  EXPECT_DOUBLE_EQ(serial.count, 1);  // eq. 8: one latency
  EXPECT_DOUBLE_EQ(serial.bytes, 3 * image);
  // One rank: no message, but the root still copies its image into the frame.
  p.N = 1;
  p.footprints.assign(1, p.I_Output);
  direct = criticalPathMessages(m, p, "parallel-direct-send", fullFrames);
  EXPECT_DOUBLE_EQ(direct.count, 0);
  EXPECT_DOUBLE_EQ(direct.localBytes, image);
  auto packed = m;
  packed.BW_Pack = 1e10;
  Refinements withPacking = fullFrames;
  withPacking.packing = true;
  EXPECT_DOUBLE_EQ(predict(packed, p, "parallel-direct-send", withPacking).network, image / 1e10);
  // The root's copy into the frame, zeroed when the frame began, at its own bandwidth.
  packed.BW_LocalCopy = 3e10;
  EXPECT_DOUBLE_EQ(localCopySeconds(packed, image, false), image / 3e10);
  EXPECT_DOUBLE_EQ(predict(packed, p, "parallel-direct-send", withPacking).network, image / 3e10);
}

// shared-cores: a node's ranks share its cores fairly, so a rank with less work frees its
// share for the slowest (processor sharing), rather than everyone running at 1/contention.
TEST(Model, SharedCoresShareFairly) {
  auto m = handParameters();
  m.cores = 2;
  auto p = handProblem();  // N = 4
  p.threadsPerRank = 1;
  p.ranksPerNode = 4;
  p.samplesPerRank = {1e6, 1e6, 1e6, 3e6};  // 0.01 s, 0.01 s, 0.01 s and 0.03 s alone
  Refinements shared;
  shared.sharedCores = shared.rayIntersection = true;
  // All four at half speed until 0.02 s, when three are done; the last 0.02 s alone.
  EXPECT_NEAR(predict(m, p, "radix-k", shared).render, 0.04, 1e-12);
  p.samplesPerRank.assign(4, 1e6);  // equal work: 4 ranks x 1 lane on 2 cores, twice as slow
  EXPECT_NEAR(predict(m, p, "radix-k", shared).render, 0.02, 1e-12);
  p.samplesPerRank = {1e6, 1e6, 1e6, 3e6};
  p.ranksPerNode = 2;  // two nodes of two ranks: each rank has a core
  EXPECT_NEAR(predict(m, p, "radix-k", shared).render, 0.03, 1e-12);
}

// upload-fixed: uploads with a fixed cost give the cost and the marginal bandwidth; with
// shared cores a host backend's upload slows by the ranks loading at once.
TEST(Model, UploadFixedSeparatesTheFixedCost) {
  std::vector<nlohmann::json> records;
  for (int side : {32, 64, 128, 192})
    records.push_back({{"ranks", 1},
                       {"image", {64, 64}},
                       {"volume", {side, side, side}},
                       {"voxel_bytes", 1},
                       {"stages", {{"upload", 1e-3 + std::pow(side, 3.0) / 8e8}}}});
  auto m = fitFromRecords(records, 2, Calibration{}).parameters;
  EXPECT_NEAR(m.T_UploadFixed, 1e-3, 1e-9);
  EXPECT_NEAR(m.BW_UploadMarginal / 8e8, 1.0, 1e-6);
  EXPECT_LT(m.BW_SystemBus, 8e8) << "without the intercept the bandwidth absorbs the fixed cost";
  Problem p = handProblem();
  Refinements fixed;
  fixed.uploadFixed = true;
  EXPECT_NEAR(predict(m, p, "radix-k", fixed).upload, 1e-3 + V_rank(p) / 8e8, 1e-12);
  m.renderOnHost = true;
  m.cores = 2;
  p.ranksPerNode = 4;
  fixed.sharedCores = true;
  EXPECT_NEAR(predict(m, p, "radix-k", fixed).upload, 4 * (1e-3 + V_rank(p) / 8e8), 1e-12);
}

// lane-count: a rank on one thread renders with the one-thread fit; oversubscribed: the
// fair-sharing render times the measured slowdown at the node's threads per core,
// interpolated in log2 of the load. Both survive a calibration file.
TEST(Model, LaneCountAndOversubscriptionUseTheirMeasurements) {
  auto m = handParameters();
  m.cores = 2;
  m.Frag_GPU = 2;
  m.T_RenderFixed = 1e-3;
  m.T_ProcessSampleMarginal = 1e-8;
  m.renderByLanes = {{1, 2e-3, 0.5e-8, 0.0}};
  m.oversubscribed = {{2.0, 1.2}, {4.0, 1.5}};
  auto p = handProblem();  // N = 4
  p.samplesPerRank.assign(4, 1e6);
  p.threadsPerRank = 1;
  p.ranksPerNode = 1;  // a core per rank: no sharing
  Refinements r;
  r.rayIntersection = r.frameOverhead = r.sharedCores = true;
  EXPECT_NEAR(predict(m, p, "radix-k", r).render, 1e-3 + 1e6 * 1e-8, 1e-12);
  r.laneCount = true;
  EXPECT_NEAR(predict(m, p, "radix-k", r).render, 2e-3 + 1e6 * 0.5e-8, 1e-12);
  r.oversubscribed = true;  // load 0.5: no slowdown
  EXPECT_NEAR(predict(m, p, "radix-k", r).render, 2e-3 + 1e6 * 0.5e-8, 1e-12);
  p.ranksPerNode = 4;  // 4 one-thread ranks on 2 cores: load 2, twice as slow, x 1.2
  EXPECT_NEAR(predict(m, p, "radix-k", r).render, 2 * (2e-3 + 1e6 * 0.5e-8) * 1.2, 1e-12);
  EXPECT_DOUBLE_EQ(sharingSlowdown(m.oversubscribed, 1.0), 1.0);
  EXPECT_NEAR(sharingSlowdown(m.oversubscribed, std::sqrt(2.0)), 1.1, 1e-12);  // halfway in log2
  EXPECT_NEAR(sharingSlowdown(m.oversubscribed, std::sqrt(8.0)), 1.35, 1e-12);
  EXPECT_DOUBLE_EQ(sharingSlowdown(m.oversubscribed, 16.0), 1.5);  // the last point held
  Calibration c;
  c.parameters = m;
  const auto back = calibrationFromJson(toJson(c), "x.json").parameters;
  ASSERT_EQ(back.renderByLanes.size(), 1u);
  EXPECT_EQ(back.renderByLanes[0].T_ProcessSampleMarginal, 0.5e-8);
  ASSERT_EQ(back.oversubscribed.size(), 2u);
  EXPECT_EQ(back.oversubscribed[1].factor, 1.5);
  auto json = toJson(c);
  json["parameters"]["oversubscribed"] = 3;
  EXPECT_THROW(calibrationFromJson(json, "x.json"), Error);
}

TEST(Model, CalibrationFilesRoundTripAndRefuseBadFields) {
  Calibration c;
  c.machine = "test";
  c.backend = "tbb";
  c.parameters = tukey().parameters;
  c.parameters.BW_Pack = 1e10;
  c.parameters.T_RenderFixed = 1e-3;
  c.parameters.T_ProcessSampleMarginal = 2e-8;
  c.parameters.T_PixelMarginal = 3e-9;
  c.parameters.renderOnHost = c.parameters.compositeOnHost = true;
  c.parameters.BW_LocalCopy = 3e10;
  const auto back = calibrationFromJson(toJson(c), "test.json");
  EXPECT_EQ(back.parameters.BW_Node, c.parameters.BW_Node);
  EXPECT_EQ(back.parameters.BW_Pack, 1e10);
  EXPECT_EQ(back.parameters.BW_LocalCopy, 3e10);
  EXPECT_EQ(back.parameters.T_RenderFixed, 1e-3);
  EXPECT_EQ(back.parameters.T_ProcessSampleMarginal, 2e-8);
  EXPECT_EQ(back.parameters.T_PixelMarginal, 3e-9);
  EXPECT_TRUE(back.parameters.renderOnHost && back.parameters.compositeOnHost);
  EXPECT_EQ(back.parameters.network.seconds, c.parameters.network.seconds);
  ASSERT_EQ(back.parameters.codecs.size(), c.parameters.codecs.size());
  EXPECT_EQ(back.parameters.codecs[1].codec, "jpeg-q50");
  EXPECT_EQ(back.parameters.codecs[1].T_EncodePixel, c.parameters.codecs[1].T_EncodePixel);
  EXPECT_EQ(back.parameters.codecs[1].d_encoded, c.parameters.codecs[1].d_encoded);
  auto json = toJson(c);
  json["parameters"]["BW_Node"] = "fast";
  EXPECT_THROW(calibrationFromJson(json, "test.json"), Error);
  json = toJson(c);
  json["parameters"].erase("s");
  try {
    calibrationFromJson(json, "bad.json");
    FAIL() << "a missing field must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'s'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(calibrationFromJson(nlohmann::json{{"x", 1}}, "x.json"), Error);
}

// T_Encode and T_Stream as docs/streaming.md writes them: each rank that holds a strip encodes
// it, the root receives the others' pieces in turn; a gathering compositor or encoding on the
// root encodes the whole frame once and streams nothing, and streamed strips never travel raw.
TEST(ModelStreaming, EncodeAndStreamAreTheirClosedForms) {
  Parameters m = tukey().parameters;
  m.s = 1e-5;
  m.BW_Node = 1e9;
  m.codecs = {{"jpeg-q50", 2e-8, 0.1}};
  Problem p;
  p.V_Total = 512.0 * 512 * 512;
  p.I_Output = 6144.0 * 3072;
  p.N = 4;
  p.Samples_Ray = 256;
  const double I = p.I_Output;
  const Prediction raw = predict(m, p, "radix-k", Refinements::none());
  EXPECT_EQ(raw.encode, 0.0);
  EXPECT_EQ(raw.stream, 0.0);
  p.codec = "jpeg-q50";
  for (const char* strips : {"parallel-direct-send", "radix-k"}) {
    const Prediction streamed = predict(m, p, strips, Refinements::none());
    EXPECT_DOUBLE_EQ(streamed.encode, I / 4 * 2e-8) << strips;
    EXPECT_DOUBLE_EQ(streamed.stream, 3 * (1e-5 + I / 4 * 0.1 / 1e9)) << strips;
    EXPECT_DOUBLE_EQ(streamed.stream, T_Stream(m, p, 4));
    EXPECT_DOUBLE_EQ(streamed.total(), streamed.volumeRendering() + streamed.network + streamed.compositingRender() +
                                           streamed.encode + streamed.stream);
  }
  // Radix-k's gather of raw strips is replaced by the stream.
  const Prediction radix = predict(m, p, "radix-k", Refinements::none());
  EXPECT_LT(radix.network, raw.network);
  const Prediction serial = predict(m, p, "serial-direct-send", Refinements::none());
  EXPECT_DOUBLE_EQ(serial.encode, I * 2e-8);
  EXPECT_EQ(serial.stream, 0.0);
  p.N = 3;  // binary swap folds 3 ranks into 2, which hold the strips
  EXPECT_DOUBLE_EQ(predict(m, p, "binary-swap", Refinements::none()).encode, I / 2 * 2e-8);
  p.encodeOnRoot = true;
  const Prediction root = predict(m, p, "radix-k", Refinements::none());
  EXPECT_DOUBLE_EQ(root.encode, I * 2e-8);
  EXPECT_EQ(root.stream, 0.0);
  p.codec = "png";
  vl3::test::expectErrorMentioning([&] { predict(m, p, "radix-k", Refinements::none()); },
                                   {"has no cost for 'png' (it has: jpeg-q50)"});
}

// Each of vl3's compositor folders declares its exchange (exchange.cpp), compiled in or not: the
// model costs each by its shape and names none itself. A compositor that declares none (the
// relay example) is left out of predictions; its own test checks that.
TEST(ModelCompositors, EveryCompositorOfVl3DeclaresItsExchange) {
  const std::vector<std::string> vl3s = {"serial-direct-send", "parallel-direct-send", "binary-swap", "radix-k"};
  for (const auto& name : vl3s) {
    EXPECT_TRUE(modelsCompositor(name)) << name;
    EXPECT_NE(builtinRegistries().compositors.find(name), nullptr) << name << " is not registered, compiled in or not";
  }
  EXPECT_EQ(modelledCompositors(), vl3s) << "by kind: the paper's gather and direct send, then the swap rounds";
  EXPECT_FALSE(modelsCompositor("no-such-compositor"));
  try {
    predict(tukey().parameters, Problem{}, "no-such-compositor", Refinements::none());
    ADD_FAILURE() << "an undeclared compositor must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no model for compositor 'no-such-compositor' (modelled: "), std::string::npos)
        << e.what();
  }
}

TEST(ModelCompositors, ShapesGiveThePapersPairAndTheRoundsOfEachRankCount) {
  EXPECT_EQ(papersCompositors(), (std::vector<std::string>{"serial-direct-send", "parallel-direct-send"}));
  EXPECT_EQ(requireExchange("serial-direct-send").kind, ExchangeShape::Kind::Gather);
  EXPECT_EQ(requireExchange("parallel-direct-send").kind, ExchangeShape::Kind::DirectSend);
  // Binary swap: the largest power of two's halves, after a fold; radix-k: N's merged factors.
  EXPECT_EQ(exchangeRounds("binary-swap", 6), (std::vector<int>{2, 2}));
  EXPECT_EQ(exchangeRounds("binary-swap", 8), (std::vector<int>{2, 2, 2}));
  EXPECT_TRUE(requireExchange("binary-swap").foldsToPowerOfTwo);
  EXPECT_EQ(exchangeRounds("radix-k", 12), (std::vector<int>{4, 3}));
  EXPECT_EQ(exchangeRounds("radix-k", 7), (std::vector<int>{7}));
  EXPECT_FALSE(requireExchange("radix-k").foldsToPowerOfTwo);
  EXPECT_TRUE(exchangeRounds("parallel-direct-send", 8).empty());
  // A fold blends one whole image more: 6 ranks fold to 4, then (1 - 1/4) of the image.
  EXPECT_DOUBLE_EQ(blendedPixelsPerRank("binary-swap", 6, 100.0), 175.0);
  EXPECT_DOUBLE_EQ(blendedPixelsPerRank("serial-direct-send", 4, 100.0), 300.0);
  EXPECT_DOUBLE_EQ(blendedPixelsPerRank("parallel-direct-send", 4, 100.0), 75.0);
}

}  // namespace
}  // namespace vl3::model
