// vl3 model as a user runs it: predictions equal the library's equations, plots are
// PNGs, calibration from records round-trips, and bad input is named.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_support.hpp"
#include "vl3/io.hpp"
#include "vl3/model/model_calibration.hpp"

namespace vl3 {
namespace {

namespace fs = std::filesystem;

test::CommandResult vl3(const std::string& args) { return test::runCommand(std::string(VL3_BINARY) + " " + args); }

TEST(ModelCli, PredictPrintsThePapersEquations) {
  const auto run = vl3("model predict --ranks 1,8,128 --compositors serial-direct-send,parallel-direct-send --json");
  ASSERT_EQ(run.exitCode, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  const auto m = model::tukey().parameters;
  ASSERT_EQ(json["studies"].size(), 2u);
  for (const auto& study : json["studies"]) {
    for (const auto& row : study["rows"]) {
      model::Problem p;
      p.N = row["ranks"].get<int>();
      p.V_Total = 2048.0 * 2048.0 * 2048.0;
      p.I_Output = 2048.0 * 2048.0;
      p.Samples_Ray = std::cbrt(p.V_Total / p.N);
      const double compositing = study["compositor"] == "serial-direct-send" ? model::T_SerialCompositing(m, p)
                                                                             : model::T_ParallelCompositing(m, p);
      EXPECT_NEAR(row["total"].get<double>(), model::T_Render(m, p) + compositing, 1e-12) << p.N;
    }
  }
}

// The paper's production run (6144x3072 on 128 GPUs of Tukey) streamed: the encode and stream
// columns are T_Encode and T_Stream of the Tukey description, and bad codec flags are named.
TEST(ModelCli, PredictStreamsTheProductionFrame) {
  const auto run =
      vl3("model predict --image 6144x3072 --volume 8192 --ranks 1,128 --compositors radix-k "
          "--codec jpeg-q50 --json");
  ASSERT_EQ(run.exitCode, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  const auto m = model::tukey().parameters;
  for (const auto& row : json["studies"][0]["rows"]) {
    model::Problem p;
    p.N = row["ranks"].get<int>();
    p.I_Output = 6144.0 * 3072.0;
    p.codec = "jpeg-q50";
    EXPECT_NEAR(row["stages"]["encode"].get<double>(), model::T_Encode(m, p, p.N), 1e-12);
    EXPECT_NEAR(row["stages"]["stream"].get<double>(), model::T_Stream(m, p, p.N), 1e-12);
  }
  const auto table = vl3("model predict --image 6144x3072 --ranks 128 --compositors radix-k --codec png");
  ASSERT_EQ(table.exitCode, 0) << table.err;
  EXPECT_NE(table.out.find("encode"), std::string::npos);
  EXPECT_NE(table.out.find("streamed as png"), std::string::npos);
  const auto bad = vl3("model predict --codec webp");
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_NE(bad.err.find("no cost for 'webp' (it has: png, jpeg-q50, jpeg-q90)"), std::string::npos) << bad.err;
  const auto root = vl3("model predict --encode-on root");
  EXPECT_NE(root.exitCode, 0);
  EXPECT_NE(root.err.find("only with --codec"), std::string::npos) << root.err;
}

TEST(ModelCli, PredictWritesPlotsOfBothScalings) {
  const std::string folder = test::temporaryPath("model-plots");
  fs::remove_all(folder);
  const auto run = vl3("model predict --both --ranks 1,2,4,8 --plot " + folder);
  ASSERT_EQ(run.exitCode, 0) << run.err;
  for (const char* name : {"predict_strong_serial-direct-send.png", "predict_weak_parallel-direct-send.png"}) {
    const std::string png = folder + "/" + name;
    int width = 0, height = 0;
    readPngRgba8(png, width, height);
    EXPECT_EQ(width, 900) << png;
    EXPECT_TRUE(fs::exists(fs::path(png).replace_extension(".gp"))) << "the gnuplot script stays beside it";
  }
  EXPECT_NE(run.out.find("weak scaling, parallel-direct-send"), std::string::npos);
}

TEST(ModelCli, CalibratesFromRenderRecords) {
  const std::string timings = test::temporaryPath("records.json"), folder = test::temporaryPath("calibration");
  fs::remove(timings);
  fs::remove_all(folder);
  for (const char* size : {"64x64", "128x128"}) {
    const auto render = vl3(std::string("render --input synthetic:field:32 --backend tbb --frames 2 --quiet --size ") +
                            size + " --out " + test::temporaryPath("c.png") + " --timings " + timings + ".part");
    ASSERT_EQ(render.exitCode, 0) << render.err;
    std::ofstream(timings, std::ios::app) << readTextFile(timings + ".part");
  }
  const auto run =
      vl3("model calibrate --from-records " + timings + " --records-backend tbb --lanes 2 --out " + folder);
  ASSERT_EQ(run.exitCode, 0) << run.err;
  const auto calibration = model::readCalibration(folder + "/tbb.json");
  EXPECT_GT(calibration.parameters.T_ProcessSample, 0.0);
  EXPECT_EQ(calibration.parameters.Frag_GPU, 2.0);
  EXPECT_TRUE(calibration.fits.contains("T_ProcessSample"));
  EXPECT_TRUE(calibration.parameters.renderOnHost) << "tbb reads nothing back";
  // The calibration drives a prediction, and a dry run of a scene.
  const auto predicted = vl3("model predict --calibration " + folder + "/tbb.json --volume 64 --image 256x256");
  EXPECT_EQ(predicted.exitCode, 0) << predicted.err;
  const std::string png = test::temporaryPath("dry.png");
  fs::remove(png);
  const auto dry = vl3("render --input synthetic:field:48 --backend tbb --size 64x64 --dry-run --calibration " +
                       folder + "/tbb.json --out " + png);
  ASSERT_EQ(dry.exitCode, 0) << dry.err;
  EXPECT_NE(dry.out.find("1 rank(s)"), std::string::npos) << dry.out;
  EXPECT_NE(dry.out.find("render"), std::string::npos);
  EXPECT_FALSE(fs::exists(png));
}

TEST(ModelCli, BenchBackendsComparesBackendsOnOneScene) {
  const std::string folder = test::temporaryPath("bench-calibration");
  fs::remove_all(folder);
  fs::create_directories(folder);
  model::Calibration c;
  c.backend = "tbb";
  c.parameters = model::tukey().parameters;
  model::writeCalibration(c, folder + "/tbb.json");
  const auto run =
      vl3("bench backends --input synthetic:field:32 --size 64x64 --frames 3 --backends tbb,reference "
          "--calibrations " +
          folder + " --json");
  ASSERT_EQ(run.exitCode, 0) << run.err;
  const auto columns = nlohmann::json::parse(run.out);
  ASSERT_EQ(columns.size(), 2u);
  EXPECT_EQ(columns[0]["backend"], "tbb");
  EXPECT_EQ(columns[1]["backend"], "reference");
  for (const auto& column : columns) {
    EXPECT_GT(column["samples_per_second"].get<double>(), 0.0) << column.dump();
    EXPECT_GT(column["median_seconds"]["render"].get<double>(), 0.0) << column.dump();
  }
  EXPECT_EQ(columns[0]["calibration"]["Frag_GPU"], 448.0) << "the calibrated parameters sit beside the timings";
  EXPECT_FALSE(columns[1].contains("calibration"));
  const auto table = vl3("bench backends --input synthetic:field:32 --size 64x64 --frames 2 --backends tbb");
  EXPECT_NE(table.out.find("samples/s"), std::string::npos) << table.out;
  EXPECT_NE(vl3("bench backends --backends nosuch --frames 1").exitCode, 0);
}

TEST(ModelCli, BenchEffectsTimesEachEffectAgainstThePlainScene) {
  const std::string rows = test::temporaryPath("bench-effects.json");
  fs::remove(rows);
  const auto run =
      vl3("bench effects --input synthetic:marschner-lobb:24 --size 32x32 --frames 2 --repeats 1 --backends "
          "reference,tbb --json " +
          rows);
  ASSERT_EQ(run.exitCode, 0) << run.err;
  EXPECT_NE(run.out.find("| tbb | shade |"), std::string::npos) << run.out;
  const auto table = nlohmann::json::parse(readTextFile(rows));
  std::map<std::string, double> samples;
  for (const auto& row : table) {
    const std::string key = row["backend"].get<std::string>() + " " + row["effect"].get<std::string>();
    samples[key] = row["samples"].get<double>();
    EXPECT_GT(row["seconds"].get<double>(), 0.0) << key;
    if (row["effect"] == "plain") {
      EXPECT_EQ(row["ratio"].get<double>(), 1.0);
    }
  }
  for (const std::string backend : {"reference", "tbb"}) {
    for (const std::string effect : {"plain", "shade", "mip", "iso", "iso+shade", "clip", "jitter", "preint"})
      EXPECT_TRUE(samples.count(backend + " " + effect)) << backend << " " << effect;
    // Counters, not times: the clip plane through the centre removes samples, shading adds none.
    EXPECT_LT(samples[backend + " clip"], 0.8 * samples[backend + " plain"]) << backend;
    EXPECT_EQ(samples[backend + " shade"], samples[backend + " plain"]) << backend;
  }
}

// accuracy.csv's rows after its header, each split at its commas.
std::vector<std::vector<std::string>> accuracyRows(const std::string& folder, std::string* header = nullptr) {
  std::ifstream csv(folder + "/accuracy.csv");
  std::string line;
  std::getline(csv, line);
  if (header) *header = line;
  std::vector<std::vector<std::string>> rows;
  while (std::getline(csv, line)) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream in(line);
    while (std::getline(in, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

// A shaded scene sweeps the gradient rules: the precomputed one counts its volume's bytes, and
// the cell's own derivative (faceted) is the furthest from central differences.
TEST(ModelCli, BenchAccuracySweepsTheGradientRulesOfAShadedScene) {
  const std::string folder = test::temporaryPath("bench-accuracy-gradients");
  fs::remove_all(folder);
  fs::create_directories(folder);
  const std::string scene = folder + "/shaded.json";
  std::ofstream(scene) << R"({"input": "synthetic:marschner-lobb:24", "size": "40x40",
    "effects": {"shading": {"specular": 0.3, "lights": [{"headlight": true}, {"direction": [1, 2, 1]}]}}})";
  const auto run = vl3("bench accuracy " + scene + " --frames 2 --backends tbb --out " + folder);
  ASSERT_EQ(run.exitCode, 0) << run.err;
  std::map<std::string, double> rmse, bytes;
  for (const auto& cells : accuracyRows(folder)) {
    ASSERT_EQ(cells.size(), 10u);
    rmse[cells[1] + " " + cells[2]] = std::stod(cells[4]);
    bytes[cells[1] + " " + cells[2]] = std::stod(cells[8]);
  }
  ASSERT_EQ(rmse.count("gradient \"trilinear\""), 1u) << run.out;
  EXPECT_EQ(bytes["gradient \"precomputed\""], 24.0 * 24 * 24 * 8);
  EXPECT_EQ(bytes["gradient \"central\""], 0.0);
  EXPECT_EQ(bytes["gradient \"trilinear\""], 0.0);
  EXPECT_GT(rmse["gradient \"trilinear\""], rmse["gradient \"central\""]);
  EXPECT_GT(rmse["gradient \"trilinear\""], rmse["gradient \"precomputed\""]);
}

TEST(ModelCli, BenchAccuracyWritesItsTablePlotsAndAParetoFront) {
  const std::string folder = test::temporaryPath("bench-accuracy");
  fs::remove_all(folder);
  const auto run =
      vl3("bench accuracy --input synthetic:marschner-lobb:24 --size 40x40 --frames 2 --backends tbb --out " + folder);
  ASSERT_EQ(run.exitCode, 0) << run.err;
  EXPECT_NE(run.out.find("| tbb | step | 0.125"), std::string::npos) << run.out;
  std::string header;
  const auto rows = accuracyRows(folder, &header);
  EXPECT_EQ(header, "backend,parameter,value,seconds,rmse,psnr_db,max_abs,ssim,extra_bytes,pareto");
  std::map<std::string, double> rmse, ssim;
  int pareto = 0;
  for (const auto& cells : rows) {
    ASSERT_EQ(cells.size(), 10u);
    rmse[cells[1] + " " + cells[2]] = std::stod(cells[4]);
    ssim[cells[1] + " " + cells[2]] = std::stod(cells[7]);
    pareto += cells[9] == "1";
  }
  EXPECT_EQ(rmse.count("gradient \"central\""), 0u) << "no gradient sweep without shading";
  EXPECT_GE(pareto, 1);
  // Finer steps converge on the reference; narrower partials and earlier termination cost accuracy.
  EXPECT_LT(rmse["step \"0.125\""], rmse["step \"1\""]);
  EXPECT_LT(rmse["step \"1\""], rmse["step \"4\""]);
  EXPECT_GT(ssim["step \"0.125\""], ssim["step \"4\""]);
  EXPECT_GT(rmse["interpolation \"nearest\""], rmse["step \"1\""]) << "nearest points cost accuracy";
  EXPECT_LE(rmse["early_termination \"1\""], rmse["early_termination \"0.9\""]);
  EXPECT_LE(rmse["partial_precision \"half (4 blocks)\""], rmse["partial_precision \"8-bit (4 blocks)\""]);
  EXPECT_TRUE(fs::exists(folder + "/accuracy.md"));
  EXPECT_TRUE(fs::exists(folder + "/accuracy_tbb.png")) << run.err;
}

TEST(ModelCli, BadInputIsNamed) {
  const std::string broken = test::temporaryPath("broken-calibration.json");
  std::ofstream(broken) << R"({"vl3_calibration": 1, "parameters": {"BW_SystemBus": 1e9}})";
  struct Case {
    std::string args, words;
  } cases[] = {{"model predict --calibration " + broken, "Frag_GPU"},
               {"model predict --calibration /nonexistent.json", "cannot open"},
               {"model predict --refine footprint,warp", "unknown refinement 'warp'"},
               {"model predict --compositors tree", "no model for 'tree'"},
               {"model predict --ranks 0", "--ranks"},
               {"model predict --machine summit", "unknown machine 'summit'"},
               {"model ping-pong --json x.json", "mpiexec"},
               {"model calibrate --from-records /nonexistent.json --records-backend tbb", "cannot open"},
               {"render --input synthetic:field:16 --backend tbb --dry-run --calibration /nonexistent.json",
                "needs a calibration"}};
  for (const auto& c : cases) {
    const auto run = vl3(c.args);
    EXPECT_EQ(run.exitCode, 1) << c.args << "\n" << run.err;
    EXPECT_NE(run.err.find(c.words), std::string::npos) << c.args << ": " << run.err;
  }
}

}  // namespace
}  // namespace vl3
