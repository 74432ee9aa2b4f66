// Least squares by normal equations (at most three unknowns here), calibration files,
// the Tukey description, and the fit of each model term from frame records.
#include "vl3/model/model_calibration.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <optional>

#include "vl3/compositor.hpp"
#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/pipeline/frame_loop.hpp"
#include "vl3/timing.hpp"
#include "vl3/wire.hpp"

namespace vl3::model {

LinearFit fitLeastSquares(const std::vector<std::vector<double>>& x, const std::vector<double>& y) {
  const std::size_t n = y.size();
  if (n == 0 || x.size() != n) fail("model fit", "no points to fit");
  const std::size_t k = x.front().size();
  // Timing noise is relative (a few percent of each time, over times that span orders of
  // magnitude), so each row is weighted by 1/y: the fit minimises relative residuals.
  // Normal equations A c = b with A = X^T W X, solved by Gaussian elimination with pivoting.
  std::vector<std::vector<double>> a(k, std::vector<double>(k + 1, 0.0));
  for (std::size_t i = 0; i < n; ++i) {
    const double w = y[i] > 0 ? 1.0 / (y[i] * y[i]) : 1.0;
    for (std::size_t r = 0; r < k; ++r) {
      for (std::size_t c = 0; c < k; ++c) a[r][c] += w * x[i][r] * x[i][c];
      a[r][k] += w * x[i][r] * y[i];
    }
  }
  for (std::size_t col = 0; col < k; ++col) {
    std::size_t pivot = col;
    for (std::size_t r = col + 1; r < k; ++r)
      if (std::abs(a[r][col]) > std::abs(a[pivot][col])) pivot = r;
    std::swap(a[col], a[pivot]);
    if (std::abs(a[col][col]) < 1e-300)
      fail("model fit", "the measurements do not separate the terms (vary the sizes between runs)");
    for (std::size_t r = 0; r < k; ++r) {
      if (r == col) continue;
      const double f = a[r][col] / a[col][col];
      for (std::size_t c = col; c <= k; ++c) a[r][c] -= f * a[col][c];
    }
  }
  LinearFit fit;
  fit.points = n;
  for (std::size_t r = 0; r < k; ++r) fit.coefficients.push_back(a[r][k] / a[r][r]);
  double squares = 0;
  std::vector<double> relative;
  for (std::size_t i = 0; i < n; ++i) {
    double predicted = 0;
    for (std::size_t c = 0; c < k; ++c) predicted += fit.coefficients[c] * x[i][c];
    squares += (predicted - y[i]) * (predicted - y[i]);
    if (y[i] > 0) relative.push_back(std::abs(predicted - y[i]) / y[i]);
  }
  fit.rmsResidual = std::sqrt(squares / static_cast<double>(n));
  fit.medianRelativeResidual = medianOf(relative);
  return fit;
}

nlohmann::json fitJson(const LinearFit& fit, const std::string& from) {
  nlohmann::json json = {
      {"points", fit.points}, {"rms_s", fit.rmsResidual}, {"median_relative", fit.medianRelativeResidual}};
  if (!from.empty()) json["from"] = from;
  return json;
}

MachineDescription tukey() {
  MachineDescription d;
  Parameters& m = d.parameters;
  m.name = "tukey (paper section 5: 2 Tesla M2070 per node, PCIe 2.0 x16, QDR InfiniBand, MVAPICH2)";
  m.BW_SystemBus = 5.5e9;
  m.Frag_GPU = 448;
  m.T_ProcessSample = 448.0 / 4.0e9;
  m.BW_Node = 3.2e9;
  m.s = 1.7e-6;
  m.T_BlendImages = 448.0 / 20.0e9;
  m.d_voxel = 1;
  m.d_pixel = 4;
  m.BW_Readback = 5.0e9;
  // A QDR InfiniBand curve shaped like OSU osu_latency/osu_bw on MVAPICH2: latency-bound
  // below 4 KiB, half of peak near 16 KiB, peak from 1 MiB.
  m.network.bytes = {8, 1024, 4096, 16384, 65536, 262144, 1048576, 4194304};
  m.network.seconds = {1.7e-6, 2.6e-6, 4.0e-6, 10.0e-6, 28.0e-6, 92.0e-6, 340.0e-6, 1330.0e-6};
  m.cores = 16;
  // Streaming: the nodes' CPU cores encode (the paper's vl3 encoded on the CPU after readback).
  m.codecs = {{"png", 45e-9, 0.28}, {"jpeg-q50", 20e-9, 0.025}, {"jpeg-q90", 22e-9, 0.064}};
  d.sources = {
      "BW_SystemBus = 5.5 GB/s: PCIe 2.0 x16 is 8 GB/s raw; NVIDIA SDK bandwidthTest (the paper's tool) typically "
      "reads 5-6 GB/s pinned host-to-device on such nodes (assumed, not in the paper)",
      "BW_Readback = 5.0 GB/s: device-to-host on the same bus, typically a little slower (assumed; split-bus only)",
      "Frag_GPU = 448: CUDA cores of a Tesla M2070 (NVIDIA specification)",
      "T_ProcessSample = 448 / 4e9 s: about 4 G trilinear 8-bit samples per second per M2070 (texture rate 32 "
      "texels/clock x 14 SMs x 1.15 GHz, halved for trilinear and again for the shader; assumed)",
      "BW_Node = 3.2 GB/s: QDR InfiniBand 4x is 40 Gb/s signalling, 32 Gb/s data; OSU osu_bw on MVAPICH2 reaches "
      "about 3.2 GB/s (assumed from typical OSU results, not in the paper)",
      "s = 1.7 us: OSU osu_latency on QDR InfiniBand with MVAPICH2, small messages (assumed, typical)",
      "T_BlendImages = 448 / 20e9 s: an M2070 blends about 20 G RGBA8 pixels per second (ROP rate; assumed)",
      "d_voxel = 1 byte (the paper's 8-bit data), d_pixel = 4 bytes (RGBA, the paper's example)",
      "network curve (network-curve only): one-way times shaped like OSU results on QDR/MVAPICH2 (assumed)",
      "cores = 16 per node (AMD Dual Opteron 6128, paper section 5); 2 GPUs per node",
      "codecs (streaming only): one Opteron 6128 core (2 GHz, 2010) encodes at half the rate `vl3 model calibrate` "
      "measured on one core of this machine (AMD EPYC, 2026-12-22): PNG 45 ns a pixel (22 ns here), JPEG quality 50 "
      "with 4:2:0 chroma 20 ns (9.5), quality 90 with 4:4:4 22 ns (10.7); compressed sizes as measured here on a "
      "rendered frame: 0.28, 0.025 and 0.064 bytes a pixel (assumed)"};
  return d;
}

namespace {

nlohmann::json exchangesJson(const std::vector<RankNetwork>& exchanges) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& e : exchanges) {
    list.push_back({{"ranks", e.ranks}, {"s", e.s}, {"BW_Node", e.BW_Node}});
    if (!e.compositor.empty()) list.back()["compositor"] = e.compositor;
    if (e.blendFactor > 0) list.back()["blend_factor"] = e.blendFactor;
  }
  return list;
}

nlohmann::json renderByLanesJson(const std::vector<LaneRender>& fits) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& f : fits)
    list.push_back({{"lanes", f.lanes},
                    {"T_RenderFixed", f.T_RenderFixed},
                    {"T_ProcessSampleMarginal", f.T_ProcessSampleMarginal},
                    {"T_PixelMarginal", f.T_PixelMarginal},
                    {"T_VoxelMarginal", f.T_VoxelMarginal}});
  return list;
}

nlohmann::json codecsJson(const std::vector<CodecCost>& codecs) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& c : codecs)
    list.push_back({{"codec", c.codec}, {"T_EncodePixel", c.T_EncodePixel}, {"d_encoded", c.d_encoded}});
  return list;
}

nlohmann::json oversubscribedJson(const std::vector<SharingSlowdown>& points) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& point : points) list.push_back({{"load", point.load}, {"factor", point.factor}});
  return list;
}

// Every number of Parameters under its JSON name: written and read from this one list.
struct NumberField {
  const char* name;
  double Parameters::*member;
  bool required;  // files from before a refinement existed lack its numbers
};
constexpr NumberField kNumbers[] = {{"BW_SystemBus", &Parameters::BW_SystemBus, true},
                                    {"Frag_GPU", &Parameters::Frag_GPU, true},
                                    {"T_ProcessSample", &Parameters::T_ProcessSample, true},
                                    {"BW_Node", &Parameters::BW_Node, true},
                                    {"s", &Parameters::s, true},
                                    {"T_BlendImages", &Parameters::T_BlendImages, true},
                                    {"d_voxel", &Parameters::d_voxel, true},
                                    {"d_pixel", &Parameters::d_pixel, true},
                                    {"BW_Readback", &Parameters::BW_Readback, false},
                                    {"BW_Pack", &Parameters::BW_Pack, false},
                                    {"BW_LocalCopy", &Parameters::BW_LocalCopy, false},
                                    {"T_RenderFixed", &Parameters::T_RenderFixed, false},
                                    {"T_ProcessSampleMarginal", &Parameters::T_ProcessSampleMarginal, false},
                                    {"T_PixelMarginal", &Parameters::T_PixelMarginal, false},
                                    {"T_VoxelMarginal", &Parameters::T_VoxelMarginal, false},
                                    {"T_BlendCopy", &Parameters::T_BlendCopy, false},
                                    {"T_UploadFixed", &Parameters::T_UploadFixed, false},
                                    {"BW_UploadMarginal", &Parameters::BW_UploadMarginal, false}};
// The measured curves under their JSON names; files from before a refinement lack its curve.
constexpr std::pair<const char*, MeasuredCurve Parameters::*> kCurves[] = {
    {"network_curve", &Parameters::network},
    {"local_copy_curve", &Parameters::localCopyCurve},
    {"first_layer_curve", &Parameters::firstLayerCurve}};
constexpr std::pair<const char*, bool Parameters::*> kFlags[] = {{"composite_on_host", &Parameters::compositeOnHost},
                                                                 {"render_on_host", &Parameters::renderOnHost}};

nlohmann::json parametersToJson(const Parameters& m) {
  nlohmann::json json = {{"cores", m.cores},
                         {"exchanges", exchangesJson(m.exchanges)},
                         {"gathers", exchangesJson(m.gathers)},
                         {"render_by_lanes", renderByLanesJson(m.renderByLanes)},
                         {"oversubscribed", oversubscribedJson(m.oversubscribed)},
                         {"codecs", codecsJson(m.codecs)},
                         {"name", m.name}};
  for (const auto& field : kNumbers) json[field.name] = m.*(field.member);
  for (const auto& [name, curve] : kCurves) json[name] = {{"bytes", (m.*curve).bytes}, {"seconds", (m.*curve).seconds}};
  for (const auto& [name, flag] : kFlags) json[name] = m.*flag;
  return json;
}

MeasuredCurve curveFromJson(const nlohmann::json& json, const std::string& field, const std::string& where) {
  MeasuredCurve curve;
  try {
    curve.bytes = json.at("bytes").get<std::vector<double>>();
    curve.seconds = json.at("seconds").get<std::vector<double>>();
  } catch (const nlohmann::json::exception&) {
    fail(where, "calibration field '" + field + "' needs arrays 'bytes' and 'seconds'");
  }
  if (curve.bytes.size() != curve.seconds.size())
    fail(where, "calibration field '" + field + "' has arrays of different lengths");
  for (std::size_t i = 0; i < curve.bytes.size(); ++i) {
    if (!std::isfinite(curve.seconds[i]) || curve.seconds[i] < 0 || !std::isfinite(curve.bytes[i]))
      fail(where, "calibration field '" + field + "' must hold finite, non-negative times");
    if (i > 0 && !(curve.bytes[i] > curve.bytes[i - 1]))
      fail(where, "calibration field '" + field + "' sizes must increase");
  }
  return curve;
}

double number(const nlohmann::json& json, const char* field, const std::string& where) {
  if (!json.contains(field) || !json[field].is_number())
    fail(where, std::string("calibration field '") + field + "' is missing or not a number");
  const double value = json[field].get<double>();
  if (!std::isfinite(value) || value < 0)
    fail(where, std::string("calibration field '") + field + "' must be finite and not negative");
  return value;
}

}  // namespace

nlohmann::json toJson(const Calibration& c) {
  return {{"vl3_calibration", 1}, {"machine", c.machine},
          {"backend", c.backend}, {"parameters", parametersToJson(c.parameters)},
          {"fits", c.fits},       {"notes", c.notes}};
}

Calibration calibrationFromJson(const nlohmann::json& json, const std::string& where) {
  if (!json.is_object() || !json.contains("vl3_calibration"))
    fail(where, "not a vl3 calibration file (no \"vl3_calibration\" field)");
  if (!json.contains("parameters") || !json["parameters"].is_object())
    fail(where, "calibration has no \"parameters\" object");
  const auto& p = json["parameters"];
  Calibration c;
  c.machine = json.value("machine", "");
  c.backend = json.value("backend", "");
  Parameters& m = c.parameters;
  for (const auto& field : kNumbers)
    if (field.required || p.contains(field.name)) m.*(field.member) = number(p, field.name, where);
  m.cores = p.contains("cores") ? static_cast<int>(number(p, "cores", where)) : 0;
  // Lists of fits; files from before a refinement existed lack its list.
  const auto list = [&](const char* field) {
    if (!p.contains(field)) return nlohmann::json::array();
    if (!p[field].is_array()) fail(where, std::string("calibration field '") + field + "' must be an array");
    return p[field];
  };
  for (const auto& [field, fits] : {std::pair{"exchanges", &m.exchanges}, {"gathers", &m.gathers}})
    for (const auto& e : list(field))
      fits->push_back({static_cast<int>(number(e, "ranks", where)), number(e, "s", where), number(e, "BW_Node", where),
                       e.value("compositor", std::string()),
                       e.contains("blend_factor") ? number(e, "blend_factor", where) : 0.0});
  for (const auto& f : list("render_by_lanes"))
    m.renderByLanes.push_back({static_cast<int>(number(f, "lanes", where)), number(f, "T_RenderFixed", where),
                               number(f, "T_ProcessSampleMarginal", where), number(f, "T_PixelMarginal", where),
                               number(f, "T_VoxelMarginal", where)});
  for (const auto& point : list("oversubscribed"))
    m.oversubscribed.push_back({number(point, "load", where), number(point, "factor", where)});
  for (const auto& codec : list("codecs")) {
    if (!codec.contains("codec") || !codec["codec"].is_string())
      fail(where, "a calibration codec needs its name, 'codec'");
    m.codecs.push_back(
        {codec["codec"].get<std::string>(), number(codec, "T_EncodePixel", where), number(codec, "d_encoded", where)});
  }
  m.name = p.value("name", c.machine);
  for (const auto& [field, flag] : kFlags) {
    if (!p.contains(field)) continue;
    if (!p[field].is_boolean()) fail(where, std::string("calibration field '") + field + "' must be true or false");
    m.*flag = p[field].get<bool>();
  }
  if (m.Frag_GPU < 1) fail(where, "calibration field 'Frag_GPU' must be at least 1");
  for (const auto& [field, curve] : kCurves)
    if (p.contains(field)) m.*curve = curveFromJson(p[field], field, where);
  c.fits = json.value("fits", nlohmann::json::object());
  c.notes = json.value("notes", nlohmann::json::array());
  return c;
}

Calibration readCalibration(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, "cannot open the calibration file");
  nlohmann::json json;
  try {
    in >> json;
  } catch (const nlohmann::json::exception& e) {
    fail(path, std::string("not valid JSON: ") + e.what());
  }
  return calibrationFromJson(json, path);
}

void writeCalibration(const Calibration& calibration, const std::string& path) {
  const std::string text = toJson(calibration).dump(2) + "\n";
  writeFileAtomically(path, [&](std::FILE* file) {
    if (std::fwrite(text.data(), 1, text.size(), file) != text.size()) fail(path, "cannot write the calibration");
  });
}

double blendedPixelsPerRank(const std::string& compositor, int ranks, double imagePixels) {
  const double n = ranks;
  if (ranks <= 1) return 0.0;
  const ExchangeShape& shape = requireExchange(compositor);
  if (shape.kind == ExchangeShape::Kind::Gather) return (n - 1) * imagePixels;
  if (shape.kind == ExchangeShape::Kind::DirectSend) return (n - 1) * imagePixels / n;
  // Swap rounds: each round blends (k - 1) pieces of region / k, and the region shrinks by
  // k; all end at (1 - 1/P) of the image; a fold adds one image.
  const int power = largestPowerOfTwo(ranks);
  return (1.0 - 1.0 / power) * imagePixels + (shape.foldsToPowerOfTwo && power != ranks ? imagePixels : 0.0);
}

double copiedPixelsPerRank(const std::string& compositor, int ranks, double imagePixels) {
  if (ranks < 1 || (ranks == 1 && !modelsCompositor(compositor))) return 0.0;  // a lone rank's record names none
  const ExchangeShape& shape = requireExchange(compositor);
  if (shape.kind == ExchangeShape::Kind::Gather) return imagePixels;
  if (shape.kind == ExchangeShape::Kind::DirectSend) return imagePixels / ranks;
  if (ranks == 1) return 0.0;  // swap rounds keep a lone image as it is
  const bool fold = shape.foldsToPowerOfTwo && largestPowerOfTwo(ranks) != ranks;
  double copied = fold ? imagePixels : 0.0, region = imagePixels;  // the fold's first layer
  for (const int k : exchangeRounds(compositor, ranks)) {
    region /= k;
    copied += region;
  }
  return copied;
}

namespace {

double stage(const nlohmann::json& record, const char* name) {
  return record.contains("stages") ? record["stages"].value(name, 0.0) : 0.0;
}
double counter(const nlohmann::json& record, const char* name) {
  return record.contains("counters") ? record["counters"].value(name, 0.0) : 0.0;
}
double product(const nlohmann::json& array) {
  double p = 1;
  for (const auto& v : array) p *= v.get<double>();
  return p;
}

void record(Calibration& c, const std::string& term, const LinearFit& fit) { c.fits[term] = fitJson(fit); }

// Fits seconds = coefficient * x over the records where the stage ran; false if none.
bool fitOne(const std::vector<std::pair<double, double>>& points, double& coefficient, LinearFit& fit) {
  if (points.empty()) return false;
  std::vector<std::vector<double>> x;
  std::vector<double> y;
  for (const auto& [regressor, seconds] : points) {
    x.push_back({regressor});
    y.push_back(seconds);
  }
  fit = fitLeastSquares(x, y);
  coefficient = fit.coefficients[0];
  return coefficient > 0;
}

// The messages the model puts on a record's critical path (the exchange, the gather to the
// root), as it counts them for a prediction: the active rectangles of the blocks' footprints
// seen by the record's camera, runs as the record sent them (at the ratio it measured), in its wire format (records
// from before cameras were written: full frames, and none with runs, whose bytes depend on the image); none for a
// single rank, a compositor the model does not know, or no network stage.
std::optional<MessageTally> networkTally(const nlohmann::json& r, const std::string& compositor, int ranks,
                                         double pixels, const Parameters& m) {
  if (ranks < 2 || stage(r, "network") <= 0 || !modelsCompositor(compositor)) return std::nullopt;
  Problem p;
  p.N = ranks;
  p.I_Output = pixels;
  p.wireScale = wireScaleOf(r.value("wire", std::string("float32")), compositor, ranks);  // as the run sent them
  Refinements planned;
  planned.footprint = true;
  planned.gatherToRoot = true;
  const auto camera = recordCamera(r);
  const auto geometry = recordGeometry(r);
  if (camera && geometry && r.contains("image")) {
    measureBlockFootprints(p, *geometry, *camera, r["image"][0].get<int>(), r["image"][1].get<int>(),
                           r.value("step", 1.0));
    p.runs = r.value("compress", false);
    p.runsRatio = measuredRunsRatio({r});
    p.inPlace = r.value("in_place", false);
    planned.activePixels = true;
  } else {
    if (r.value("compress", false)) return std::nullopt;
    p.footprints.assign(static_cast<std::size_t>(ranks), pixels);
  }
  return criticalPathMessages(m, p, compositor, planned);
}

}  // namespace

double measuredRunsRatio(const std::vector<nlohmann::json>& records, std::size_t first) {
  double runs = 0, raw = 0;
  for (std::size_t i = first; i < records.size(); ++i) {
    runs += counter(records[i], "runs_bytes");
    raw += counter(records[i], "runs_raw_bytes");
  }
  return raw > 0 ? runs / raw : 0.0;
}

namespace {

// upload-fixed: upload = T_UploadFixed + bytes / BW_UploadMarginal, kept where both are
// positive (a block's load has costs that do not grow with it: threads, first touches).
void fitUploadFixed(const std::vector<std::pair<double, double>>& upload, Calibration& c) {
  std::vector<std::vector<double>> x;
  std::vector<double> y;
  for (const auto& [bytes, seconds] : upload) {
    x.push_back({1.0, bytes});
    y.push_back(seconds);
  }
  if (y.size() < 3) return;
  const auto fit = fitLeastSquares(x, y);
  if (fit.coefficients[0] <= 0 || fit.coefficients[1] <= 0) return;
  c.parameters.T_UploadFixed = fit.coefficients[0];
  c.parameters.BW_UploadMarginal = 1.0 / fit.coefficients[1];
  record(c, "T_UploadFixed,BW_UploadMarginal", fit);
}

// frame-overhead: render = T_RenderFixed + samples per lane x T_ProcessSampleMarginal
// + pixels per lane x T_PixelMarginal (the rays that hit the block: set up, walked and
// written; a record's `footprint_pixels`, else its whole image) + block voxels per lane x
// T_VoxelMarginal (a frame brings its block into cache: at few rays per voxel each sample
// misses, at many the misses are per voxel). The fullest set of columns whose fit keeps
// every term positive wins; a column that does not vary between records is left out.
void fitFrameOverhead(const std::vector<std::array<double, 4>>& points, Calibration& c) {
  if (points.size() < 4) return;
  auto varies = [&](std::size_t column) {
    const auto [low, high] = std::minmax_element(points.begin(), points.end(),
                                                 [&](const auto& a, const auto& b) { return a[column] < b[column]; });
    return (*high)[column] > 1.5 * (*low)[column];
  };
  const bool pixelsVary = varies(1), voxelsVary = varies(2);
  for (const auto& [withPixels, withVoxels] : {std::pair{true, true}, {false, true}, {true, false}, {false, false}}) {
    if ((withPixels && !pixelsVary) || (withVoxels && !voxelsVary)) continue;
    std::vector<std::vector<double>> x;
    std::vector<double> y;
    for (const auto& point : points) {
      x.push_back({1.0, point[0]});
      if (withPixels) x.back().push_back(point[1]);
      if (withVoxels) x.back().push_back(point[2]);
      y.push_back(point[3]);
    }
    LinearFit fitted;
    try {
      fitted = fitLeastSquares(x, y);
    } catch (const Error&) {
      continue;  // these columns are not independent in these records
    }
    const auto& k = fitted.coefficients;
    if (k[1] <= 0 || std::any_of(k.begin(), k.end(), [](double v) { return !(v >= 0) || !std::isfinite(v); })) continue;
    Parameters& m = c.parameters;
    m.T_RenderFixed = k[0];
    m.T_ProcessSampleMarginal = k[1];
    m.T_PixelMarginal = withPixels ? k[2] : 0.0;
    m.T_VoxelMarginal = withVoxels ? k.back() : 0.0;
    std::string terms = "T_RenderFixed,T_ProcessSampleMarginal";
    if (withPixels) terms += ",T_PixelMarginal";
    if (withVoxels) terms += ",T_VoxelMarginal";
    record(c, terms, fitted);
    return;
  }
}

// s and BW_Node from the network stage against the critical path's latencies and bytes;
// where noise makes the latency negative, the bandwidth alone (s = 0), said in the fit.
void fitNetwork(const std::vector<std::vector<double>>& x, const std::vector<double>& y, Calibration& c) {
  if (y.size() < 2) return;
  // Records composited in place sent no bytes: they measure no link (BW_Node stays as it was).
  if (std::none_of(x.begin(), x.end(), [](const auto& row) { return row[1] > 0; })) return;
  auto fit = fitLeastSquares(x, y);
  if (fit.coefficients[0] > 0 && fit.coefficients[1] > 0) {
    c.parameters.s = fit.coefficients[0];
    c.parameters.BW_Node = 1.0 / fit.coefficients[1];
    record(c, "s,BW_Node", fit);
    return;
  }
  std::vector<std::vector<double>> bytesOnly;
  for (const auto& row : x) bytesOnly.push_back({row[1]});
  fit = fitLeastSquares(bytesOnly, y);
  if (fit.coefficients[0] <= 0) return;
  c.parameters.s = 0;
  c.parameters.BW_Node = 1.0 / fit.coefficients[0];
  c.fits["s,BW_Node"] = fitJson(fit, "bytes alone: with a latency term the fit made it negative");
}

}  // namespace

Calibration fitFromRecords(const std::vector<nlohmann::json>& records, double lanes, const Calibration& start) {
  Calibration c = start;
  Parameters& m = c.parameters;
  m.Frag_GPU = lanes;
  std::vector<std::pair<double, double>> upload, render, readback, blend;
  std::vector<std::array<double, 4>> renderFits;  // samples, pixels, voxels per lane; seconds
  std::vector<std::vector<double>> networkX;
  std::vector<double> networkY;
  for (const auto& r : records) {
    const double ranks = r.value("ranks", 1);
    const double pixels = r.contains("image") ? product(r["image"]) : 0.0;
    const double voxels = r.contains("volume") ? product(r["volume"]) : 0.0;
    const double voxelBytes = r.value("voxel_bytes", 1.0);
    if (stage(r, "upload") > 0) upload.push_back({voxels / ranks * voxelBytes, stage(r, "upload")});
    if (stage(r, "render") > 0 && counter(r, "samples") > 0)
      renderFits.push_back({counter(r, "samples") / ranks / lanes, r.value("footprint_pixels", pixels) / lanes,
                            voxels / ranks / lanes, stage(r, "render")});
    if (stage(r, "readback") > 0) readback.push_back({pixels * m.d_pixel, stage(r, "readback")});
    const std::string compositor = r.value("compositor", "");
    // The first layer's copy, where its cost is known, is not T_BlendImages' to carry.
    const double blended = blendedPixelsPerRank(compositor, static_cast<int>(ranks), pixels);
    const double copying =
        firstLayerCopySeconds(m, copiedPixelsPerRank(compositor, static_cast<int>(ranks), pixels), true);
    if (stage(r, "blend") > 0 && blended > 0) blend.push_back({blended / lanes, stage(r, "blend") - copying});
    if (const auto tally = networkTally(r, compositor, static_cast<int>(ranks), pixels, m)) {
      networkX.push_back({tally->count, tally->bytes});
      networkY.push_back(std::max(0.0, stage(r, "network") - localCopySeconds(m, tally->localBytes, true)));
    }
  }
  for (const auto& [samples, pixels, voxels, seconds] : renderFits) render.push_back({samples, seconds});
  // Each term: its points, the parameter it sets, and whether that is 1 / slope.
  const struct {
    const std::vector<std::pair<double, double>>& points;
    const char* name;
    double& parameter;
    bool inverse;
  } terms[] = {{upload, "BW_SystemBus", m.BW_SystemBus, true},
               {render, "T_ProcessSample", m.T_ProcessSample, false},
               {readback, "BW_Readback", m.BW_Readback, true},
               {blend, "T_BlendImages", m.T_BlendImages, false}};
  // Rendered frames that never read back: the image is made in host memory.
  m.renderOnHost = readback.empty() && !render.empty();
  LinearFit fit;
  for (const auto& term : terms) {
    double coefficient = 0;
    if (!fitOne(term.points, coefficient, fit)) continue;
    term.parameter = term.inverse ? 1.0 / coefficient : coefficient;
    record(c, term.name, fit);
  }
  fitFrameOverhead(renderFits, c);
  fitUploadFixed(upload, c);
  fitNetwork(networkX, networkY, c);
  return c;
}

double blendFactorOf(const std::vector<nlohmann::json>& records, const Parameters& engine) {
  std::vector<double> ratios;  // measured over alone, per record
  for (const auto& r : records) {
    const int ranks = r.value("ranks", 1);
    const std::string compositor = r.value("compositor", "");
    const double pixels = r.contains("image") ? product(r["image"]) : 0.0;
    const double alone = blendSeconds(engine, blendedPixelsPerRank(compositor, ranks, pixels)) +
                         firstLayerCopySeconds(engine, copiedPixelsPerRank(compositor, ranks, pixels), true);
    const double measured = stage(r, "blend");
    if (alone > 0 && measured > 0) ratios.push_back(measured / alone);
  }
  return medianOf(ratios);  // 0 without records; robust to a frame whose rank was preempted
}

WireFormat wireFormatOf(const std::string& wire, const std::string& compositor, int ranks) {
  // auto differs by compositor: its encodings decide the format, as the run decides it.
  return wire == "auto" ? autoWire(&requireExchange(compositor), ranks)
                        : wireFormatNamed(wire).value_or(WireFormat::Float32);
}

double wireScaleOf(const std::string& wire, const std::string& compositor, int ranks) {
  const WireFormat format = wireFormatOf(wire, compositor, ranks);
  return static_cast<double>(wireBytesPerPixel(format)) / static_cast<double>(wireBytesPerPixel(WireFormat::Float32));
}

std::vector<CompositorPrediction> predictFrame(const Parameters& m, const Geometry& geometry, int width, int height,
                                               double step, int ranks, double threadsPerRank, const Camera& camera,
                                               std::optional<bool> compress, const std::vector<std::string>& available,
                                               const std::string& codec, bool onRoot, const std::string& wire,
                                               bool inPlace) {
  Problem p;
  p.inPlace = inPlace && ranks > 1;
  p.codec = codec;
  p.encodeOnRoot = onRoot;
  p.N = ranks;
  p.V_Total = static_cast<double>(geometry.dims.x) * static_cast<double>(geometry.dims.y) *
              static_cast<double>(geometry.dims.z);
  p.I_Output = static_cast<double>(width) * height;
  p.ranksPerNode = ranks;
  p.threadsPerRank = threadsPerRank;
  measureBlockFootprints(p, geometry, camera, width, height, step);
  const Refinements refine = Refinements::all();
  std::vector<CompositorPrediction> out;
  for (const auto& name : available) {
    if (!modelsCompositor(name)) continue;
    p.wireScale = wireScaleOf(wire, name, ranks);
    p.runs = predictedRuns(m, p, compress, wireFormatOf(wire, name, ranks));
    out.push_back({name, predict(m, p, name, refine)});
  }
  return out;
}

std::string writtenCodec(const Parameters& m, const std::string& out) {
  if (out.empty()) return "";
  for (const auto& cost : m.codecs)
    if (cost.codec == "png") return "png";
  return "";  // a calibration from before the streaming terms
}

const CompositorPrediction& fastest(const std::vector<CompositorPrediction>& predictions) {
  if (predictions.empty()) fail("--compositor auto", "the model knows none of the available compositors");
  return *std::min_element(predictions.begin(), predictions.end(),
                           [](const auto& a, const auto& b) { return a.stages.total() < b.stages.total(); });
}

}  // namespace vl3::model
