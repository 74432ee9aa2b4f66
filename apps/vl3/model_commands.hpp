// vl3 model predict / calibrate / validate / ping-pong and vl3 bench backends: the
// performance model as users run it. Each returns the process exit code.
#pragma once
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "vl3/communicator.hpp"
#include "vl3/model/model.hpp"
#include "vl3/pipeline/scene.hpp"
#include "vl3/timing.hpp"

namespace vl3::app {

// A scaling study as the paper's section 5 sets it up.
struct ScalingSetup {
  std::string scaling = "strong";  // strong: fixed volume and image; weak: fixed per rank
  Index3 volume{0};                // strong: the volume; weak: voxels per rank (0: the paper's)
  int width = 0, height = 0;       // strong: the image; weak: pixels per rank (0: the paper's)
  double voxelBytes = 0;           // 0: the machine's d_voxel
  double step = 1;                 // samples per voxel spacing
  std::string codec;               // streaming: frames encoded in this codec (empty: not encoded)
  bool encodeOnRoot = false;       // streaming: rank 0 encodes after a raw gather
};

// One point of a study: the model's Problem and what the geometric refinements need.
struct ScalingPoint {
  model::Problem problem;
  Geometry geometry;
  int width = 0, height = 0;
};
ScalingPoint scalingPoint(const ScalingSetup& setup, int ranks);

struct PredictOptions {
  ScalingSetup setup;
  std::string machine = "tukey";  // built-in description, unless `calibration` is given
  std::string calibration;
  std::vector<int> ranks;                // default 1, 2, 4, ..., 128
  std::vector<std::string> compositors;  // default the paper's two
  std::string refine = "none";
  std::string plotDir;  // PNG plots (and their data) here when set
  bool json = false;
  bool both = false;  // strong and weak
};
int modelPredict(const PredictOptions& options, std::ostream& out);

// A plot of the four per-stage curves in the paper's colours (Figures 2 and 3).
struct Plot;
Plot stagePlot(const std::string& title, const std::vector<int>& ranks, const std::vector<double>& volume,
               const std::vector<double>& network, const std::vector<double>& render, const std::vector<double>& total);

// Shared by the model commands: this executable under mpiexec with `ranks` ranks (the
// flags Open MPI needs as root, oversubscribed, threads not bound to one core), a median,
// and the frame records of a --timings file from frame `skip` on.
std::string mpiexecSelf(int ranks);
// The model's problem for `vl3 render --input synthetic:field:SIDE --size WxH` on
// `ranks` ranks of this node with `threads` each (default camera and step), seen at
// frame `frame` of `frames` of its orbit; with `footprints`, each block's footprint and
// samples are measured (the refinements footprint and ray-intersection).
model::Problem runProblem(int side, int width, int height, int ranks, int threads, int frame, int frames,
                          bool footprints);
// This vl3 executable, quoted for a shell command.
std::string selfCommand();
// Runs `LAUNCHER render ARGUMENTS --quiet` with its frame, timings and output in `folder`
// (LAUNCHER: selfCommand() or mpiexecSelf(n)) and returns the frame records; throws
// vl3::Error with the command and what it printed when it fails.
std::vector<nlohmann::json> renderRecordsOf(const std::string& launcher, const std::string& arguments,
                                            const std::string& folder);
std::vector<nlohmann::json> readRecords(const std::string& path, std::size_t skip = 0);
// The first frames fault in fresh buffers and MPI's connections (a 1 MB exchange takes
// 12 ms in frame 0 and 0.6 ms from frame 3 here): steady stages are taken from here on.
inline constexpr std::size_t kWarmUpFrames = 2;

// The machine's parameters: a calibration file, or a built-in description by name.
model::Parameters machineParameters(const std::string& machine, const std::string& calibration);

struct CalibrateOptions {
  std::vector<std::string> backends;  // default: every available backend
  std::string out = "calibration";    // folder: one JSON per backend
  std::vector<std::string> records;   // fit from these timing files instead of measuring
  std::string fitBackend;             // the backend the records are of (fit mode)
  double lanes = 0;                   // Frag_GPU of the records (fit mode; 0: all cores)
  bool quick = false;
  bool network = true;  // ping-pong between 2 MPI ranks (launches mpiexec)
};
int modelCalibrate(const CalibrateOptions& options, std::ostream& out, std::ostream& err);

// Under mpiexec -n 2 or more: rank 0 and 1 measure one-way times over message sizes.
int modelPingPong(Communicator& comm, const std::string& jsonOut, bool quick, std::ostream& out);

struct ValidateOptions {
  std::string calibration;  // default: calibration/<backend>.json, measured first if missing
  std::string backend = "tbb";
  std::vector<int> ranks{1, 2, 4, 8};
  std::vector<std::string> compositors = model::modelledCompositors();
  std::string refine = "all";
  std::string out = "out/validate";
  int frames = 12;
  int repeats = 0;  // rounds over all runs (0: 3, or 2 with quick), so slow spells spread over them
  bool quick = false;
};
int modelValidate(const ValidateOptions& options, std::ostream& out, std::ostream& err);

struct BenchBackendsOptions {
  Scene scene;                               // rendered on each backend (out and timings are ignored)
  std::vector<std::string> backends;         // default: every available backend
  std::string calibrations = "calibration";  // folder of <backend>.json for the parameter rows
  bool json = false;
};
// vl3 bench effects and vl3 bench accuracy (one process; MIP and the partial-precision
// sweep use blocks in it).
struct BenchQualityOptions {
  Scene scene;
  std::vector<std::string> backends;  // default: every available backend
  int frames = 4;                     // per setting; the first warms up
  int repeats = 3;                    // bench effects: alternating rounds
  std::string json;                   // bench effects: also write the rows here
  std::string out = "out/accuracy";   // bench accuracy: CSV, Markdown and plots
};
// Each effect against the same scene without it, per backend, as a table.
int benchEffects(const BenchQualityOptions& options, std::ostream& out, std::ostream& err);
// The accuracy sweep: error against the converged reference and time per frame per setting.
int benchAccuracy(const BenchQualityOptions& options, std::ostream& out, std::ostream& err);

// Under mpiexec (`comm` set, more than one rank) every compositor too; rank 0 prints.
int benchBackends(const BenchBackendsOptions& options, Communicator* comm, std::ostream& out, std::ostream& err);

}  // namespace vl3::app
