// Calibrating the model: least-squares fits of its parameters from timing records,
// calibration files (JSON, one per machine and backend) and the paper's Tukey machine.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "vl3/model/model.hpp"

namespace vl3::model {

// y = sum_j coefficients[j] * x[j] by least squares weighted by 1/y^2, i.e. on relative
// residuals (no implicit intercept: pass a column of ones for one). Residuals are
// reported so a user sees how well it fits.
struct LinearFit {
  std::vector<double> coefficients;
  double rmsResidual = 0;  // seconds
  double medianRelativeResidual = 0;
  std::size_t points = 0;
};
LinearFit fitLeastSquares(const std::vector<std::vector<double>>& x, const std::vector<double>& y);
// How a fit is kept in a calibration's "fits": points, rms_s, median_relative, and
// `from` (what was measured) when given.
nlohmann::json fitJson(const LinearFit& fit, const std::string& from = "");

// The paper's cluster (section 5): 2 Tesla M2070 per node, PCIe 2.0 x16, QDR
// InfiniBand, MVAPICH2. Every number is an assumption with its source in `sources`.
struct MachineDescription {
  Parameters parameters;
  std::vector<std::string> sources;  // "parameter = value: where it comes from"
};
MachineDescription tukey();

// What a calibration found: the parameters, and per fitted term the fit's quality.
struct Calibration {
  Parameters parameters;
  std::string machine, backend;
  nlohmann::json fits = nlohmann::json::object();  // term -> {points, rms_s, median_relative}
  nlohmann::json notes = nlohmann::json::array();
};
nlohmann::json toJson(const Calibration& calibration);
// Throws vl3::Error naming `where` and the missing or malformed field.
Calibration calibrationFromJson(const nlohmann::json& json, const std::string& where);
Calibration readCalibration(const std::string& path);
void writeCalibration(const Calibration& calibration, const std::string& path);

// Fits BW_SystemBus (upload), BW_Readback, T_ProcessSample, T_BlendImages, s and
// BW_Node from frame records of `vl3 render --timings` and the bench commands.
// Terms whose stage never ran in the records keep the values of `start`.
// `lanes` is Frag_GPU for these records (a CPU backend's threads per rank).
Calibration fitFromRecords(const std::vector<nlohmann::json>& records, double lanes, const Calibration& start);
// Pixels one rank blends in a frame, as the compositors do (used to fit T_BlendImages),
// and the pixels of the first layers it copies before blending under them.
double blendedPixelsPerRank(const std::string& compositor, int ranks, double imagePixels);
double copiedPixelsPerRank(const std::string& compositor, int ranks, double imagePixels);
// The shared-blend factor of compositing records: their blend stages over what the blend
// engine alone takes for the same pixels, as `engine` has it: T_BlendImages per blended
// pixel on Frag_GPU lanes, and its first-layer copy (the measured curve where it has one).
// The median of the records' ratios; 0 without blend stages.
double blendFactorOf(const std::vector<nlohmann::json>& records, const Parameters& engine);

// The compression ratio runs measured in records from `first` on: their counters runs_bytes
// over runs_raw_bytes, summed (Problem::runsRatio); 0 where nothing travelled as runs.
double measuredRunsRatio(const std::vector<nlohmann::json>& records, std::size_t first = 0);

// A prediction of one scene's frame for each compositor the model knows and `available`
// names, with every refinement on: the footprints, their rectangles and samples of `ranks`
// equal blocks seen by `camera`, ranks sharing this node's cores with `threadsPerRank` each,
// runs as `compress` has them (nullopt: where they pay, predictedRuns); with `codec`, every
// frame encoded so (encode_on: `onRoot`).
struct CompositorPrediction {
  std::string compositor;
  Prediction stages;
};
// What a --wire name (auto: the run's own choice for this compositor and rank count) sends per
// pixel, over float32's 16 bytes: Problem::wireScale.
double wireScaleOf(const std::string& wire, const std::string& compositor, int ranks);
// The format a --wire name sends in for this compositor and rank count.
WireFormat wireFormatOf(const std::string& wire, const std::string& compositor, int ranks);

// `wire`: a --wire name; auto takes each compositor's own choice. `inPlace`: the ranks (all on
// this node) read each other's partials where they lie (--shared-memory auto).
std::vector<CompositorPrediction> predictFrame(const Parameters& m, const Geometry& geometry, int width, int height,
                                               double step, int ranks, double threadsPerRank, const Camera& camera,
                                               std::optional<bool> compress, const std::vector<std::string>& available,
                                               const std::string& codec = "", bool onRoot = false,
                                               const std::string& wire = "float32", bool inPlace = false);
// The codec a scene's frames are encoded in as `m` can cost it: png when they are written
// (`vl3 render --out`) and the calibration has it, else none.
std::string writtenCodec(const Parameters& m, const std::string& out);
// The fastest of them; throws vl3::Error when none is modelled.
const CompositorPrediction& fastest(const std::vector<CompositorPrediction>& predictions);

}  // namespace vl3::model
