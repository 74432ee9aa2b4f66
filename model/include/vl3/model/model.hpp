// The paper's performance model (section 4, equations 1-16) with its parameters named
// as in the paper, and named refinements beyond it, each switchable on its own.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "vl3/camera.hpp"
#include "vl3/compositor.hpp"
#include "vl3/volume.hpp"

namespace vl3::model {

// Seconds as measured over sizes in bytes: interpolated linearly between points and
// extended by the last segment's bandwidth; below the first point, its time (a message's
// latency floor; the copy curves start at 0 bytes in 0 s).
struct MeasuredCurve {
  std::vector<double> bytes;
  std::vector<double> seconds;
  bool empty() const { return bytes.empty(); }
  double secondsAt(double size) const;
};

// Network terms fitted from compositing exchanges run with `ranks` ranks on one node
// (exchange refinement): what a message costs there, packing and waits included.
// `compositor`: the compositor whose runs gave the fit; empty for parallel direct-send's,
// which serve every compositor without fits of its own. `blendFactor` (shared-blend
// refinement): those runs' blend stage over what the blend engine takes alone for the
// same pixels (0: not measured).
struct RankNetwork {
  int ranks = 0;
  double s = 0, BW_Node = 0;
  std::string compositor;
  double blendFactor = 0;
};
// The `exchanges` entry whose `s` is rank 0's wait at the barrier an in-place composite ends
// with, as measured at that rank count (no bytes travel: BW_Node 0).
inline constexpr const char* kInPlaceWait = "in-place";

// A rank's render with `lanes` threads (lane-count refinement): the frame-overhead fit
// measured at that thread count, since a rank's threads share tiles and wait for the
// last one (on one thread a sample costs ~8% less per lane here than on two).
struct LaneRender {
  int lanes = 0;
  double T_RenderFixed = 0, T_ProcessSampleMarginal = 0, T_PixelMarginal = 0, T_VoxelMarginal = 0;
};

// Render slowdown beyond fair sharing when a node's render threads outnumber its cores
// `load` times (oversubscribed refinement), measured under mpiexec: context switches and
// caches shared by more working sets than the cores hold.
struct SharingSlowdown {
  double load = 0, factor = 1;
};

// Machine parameters, named as in the paper. Units: bytes, seconds, bytes per second.
// Streaming (beyond the paper; docs/streaming.md): what encoding a frame in one codec costs.
struct CodecCost {
  std::string codec;         // png, jpeg-q50 (interactive frames), jpeg-q90 (stills)
  double T_EncodePixel = 0;  // seconds per pixel on one core: to 8 bits, then compressed
  double d_encoded = 0;      // compressed bytes per pixel
};
inline constexpr const char* kModelCodecs = "png, jpeg-q50, jpeg-q90";

struct Parameters {
  double BW_SystemBus = 0;     // host <-> device bandwidth (eqs 3, 5, 9, 10, 14, 15)
  double Frag_GPU = 1;         // pixels processed at once (fragment shaders; CPU threads)
  double T_ProcessSample = 0;  // seconds per sample on one fragment lane (eq 4)
  double BW_Node = 0;          // network throughput of one node (eqs 8, 13)
  double s = 0;                // one-way network latency (eqs 8, 13)
  double T_BlendImages = 0;    // seconds to blend two pixels on one lane (eqs 11, 12, 16)
  double d_voxel = 1;          // bytes per voxel
  double d_pixel = 4;          // bytes per pixel of a partial image
  // Beyond the paper (used only by the refinements that name them):
  double BW_Readback = 0;                       // split-bus: device -> host bandwidth, when it differs
  MeasuredCurve network;                        // network-curve: one-way times over sizes (a ping-pong halved)
  MeasuredCurve localCopyCurve;                 // copy-curve: the root's copy of its own image, over sizes
  MeasuredCurve firstLayerCurve;                // copy-curve: the blend engine's first-layer copy, over sizes
  double BW_Pack = 0;                           // packing: bytes per second a compositor encodes and decodes
  double BW_LocalCopy = 0;                      // gather: bytes/s of the root's strip into its frame (0: at BW_Pack)
  double T_RenderFixed = 0;                     // frame-overhead: fixed seconds of a frame's render per rank
  double T_ProcessSampleMarginal = 0;           // frame-overhead: the per-sample slope fitted beside it
  double T_PixelMarginal = 0;                   // frame-overhead: seconds per pixel of the block's footprint per lane
  double T_VoxelMarginal = 0;                   // frame-overhead: seconds per block voxel per lane (caching it)
  double T_BlendCopy = 0;                       // first-layer-copy: seconds per pixel per lane of the first layer
  double T_UploadFixed = 0;                     // upload-fixed: fixed seconds of loading a block
  double BW_UploadMarginal = 0;                 // upload-fixed: the per-byte bandwidth fitted beside it
  std::vector<RankNetwork> exchanges;           // exchange: per rank count, from measured compositing
  std::vector<RankNetwork> gathers;             // serial-gather: per rank count, from serial direct-send runs
  std::vector<LaneRender> renderByLanes;        // lane-count: render fits per threads per rank
  std::vector<SharingSlowdown> oversubscribed;  // oversubscribed: measured, by threads per core
  int cores = 0;                                // shared-cores: cores of one node (0: not modelled)
  std::vector<CodecCost> codecs;                // streaming: T_Encode and T_Stream's codecs
  // Compositors blend on the host (vl3's cpu blend engine): no image crosses a bus, so
  // the terms of eqs 9, 10, 14 and 15 are zero in predict(). False: blending on the device.
  bool compositeOnHost = false;
  // The renderer writes its image in host memory (tbb, reference): eq 5's readback is zero.
  bool renderOnHost = false;
  std::string name;  // where the numbers come from (machine, backend)
};

// What is rendered: sizes as in the paper's evaluation.
struct Problem {
  double V_Total = 0;      // voxels
  double I_Output = 0;     // pixels of the final image
  int N = 1;               // ranks, one device each
  double Samples_Ray = 0;  // samples along one ray through one rank's block
  // Beyond the paper:
  std::vector<double> footprints;      // footprint: pixels each rank's block covers
  std::vector<double> samplesPerRank;  // ray-intersection: samples each rank takes
  // active-pixels: what travels is each rank's active rectangle (by rank, in a width x height
  // frame: its block's footprint's bounding box), planned round by round as the compositors
  // plan it (vl3/exchange_plan.hpp) over the ranks front to back in `order` (empty: rank
  // order). Without rectangles, a rank sends its footprint's share of every piece.
  std::vector<PixelRect> activeRects;
  int width = 0, height = 0;
  std::vector<int> order;
  // Transparent runs skipped (--compress, or auto where they pay): of each active rectangle's
  // raw bytes, runsRatio travels when measured (a run's counters runs_bytes over runs_raw_bytes,
  // recordRunsRatio), else the footprints' covered share of their rectangles. Without rectangles
  // the ratio applies to the footprints.
  bool runs = false;
  double runsRatio = 0;  // 0: not measured
  // The ranks of one node read each other's partials in place (--shared-memory auto): the fold
  // and the first round travel only from ranks that hold a blend, the gather not at all; rank 0
  // copies the others' final rows instead (docs/distributed.md, "In place on one node").
  bool inPlace = false;
  int ranksPerNode = 1;           // shared-cores: ranks that share one node's cores
  double threadsPerRank = 0;      // shared-cores: lanes each rank asks for (0: Frag_GPU)
  std::vector<int> radixFactors;  // radix-k: the k-vector (empty: N's default factors)
  // Streaming: every frame encoded in this codec (one of kModelCodecs; empty: none), by each
  // rank its share, or by rank 0 after a raw gather (encodeOnRoot).
  std::string codec;
  bool encodeOnRoot = false;
  // The wire format's bytes per pixel over float32's (--wire: half 0.5, rgba8 0.25): scales
  // what every compositing message carries, not the readback.
  double wireScale = 1;
};

// The refinements beyond the paper; all off is the paper's model exactly.
struct Refinements {
  bool footprint = false;            // I_rank from each block's projected footprint, not I_Output/N
  bool rayIntersection = false;      // samples from the ray-block intersection, not Samples_Ray
  bool networkCurve = false;         // message-size-dependent network time from measured curves
  bool activePixels = false;         // only each block's active rectangle travels (runs: its covered pixels)
  bool sharedCores = false;          // ranks sharing a node's cores slow each other
  bool splitBus = false;             // readback at BW_Readback instead of BW_SystemBus
  bool serialBlendPerImage = false;  // serial blend term inside N x [...] as in eq 11, not eq 12
  bool gatherToRoot = false;         // parallel direct-send's final gather of strips to rank 0
  bool packing = false;              // each message also costs its encoding and decoding (BW_Pack)
  bool exchange = false;             // messages cost what compositing exchanges cost at this rank count
  bool serialGather = false;         // serial direct-send's images cost what its measured runs cost
  bool frameOverhead = false;        // render: + T_RenderFixed and per footprint pixel and block voxel
  bool uploadFixed = false;          // upload: T_UploadFixed + bytes / BW_UploadMarginal
  bool laneCount = false;            // render: the frame-overhead fit measured at the rank's thread count
  bool oversubscribed = false;       // render: x the slowdown measured at this many threads per core
  bool firstLayerCopy = false;       // blend: k layers cost one copy (T_BlendCopy) and k - 1 blends
  bool sharedBlend = false;          // blend: x the slowdown measured in compositing at this rank count
  bool copyCurve = false;            // copies within a rank cost what one-rank runs measured at that size

  static Refinements none() { return {}; }
  static Refinements all();
  // "none", "all", or a comma-separated list of the names below; throws vl3::Error.
  static Refinements parse(const std::string& list);
  std::string describe() const;
};
inline constexpr const char* kRefinementNames =
    "footprint, ray-intersection, network-curve, active-pixels, shared-cores, split-bus, serial-blend-per-image, "
    "gather, packing, frame-overhead, exchange, serial-gather, upload-fixed, lane-count, oversubscribed, "
    "first-layer-copy, shared-blend, copy-curve";

// --- The paper's equations, each as printed (docs/model.md gives the readings). ---
double V_rank(const Problem& p);                                          // V_Total / N
double I_rank(const Problem& p);                                          // I_Output / N, in pixels
double T_LoadGPU(const Parameters& m, const Problem& p);                  // eq 3
double Render_Itr(const Parameters& m, const Problem& p);                 // I_rank / Frag_GPU
double T_GPURender(const Parameters& m, const Problem& p);                // eq 4
double T_ReadBackGPU(const Parameters& m, const Problem& p);              // eq 5
double T_Render(const Parameters& m, const Problem& p);                   // eqs 2 and 6
double T_NetworkTransfer(const Parameters& m, const Problem& p);          // eq 8 (serial)
double T_LoadToGPU(const Parameters& m, const Problem& p);                // eq 9
double SerialC_Itr(const Parameters& m, const Problem& p);                // I_rank / Frag_GPU
double T_ReadBackfromGPU(const Parameters& m, const Problem& p);          // eq 10
double T_SerialGPUCompositing(const Parameters& m, const Problem& p);     // eq 11
double T_SerialCompositing(const Parameters& m, const Problem& p);        // eq 12 (with eq 7)
double T_NetworkParallel(const Parameters& m, const Problem& p);          // eq 13
double T_LoadToGPUParallel(const Parameters& m, const Problem& p);        // eq 14
double T_ReadBackfromGPUParallel(const Parameters& m, const Problem& p);  // eq 15
double ParallelC_Itr(const Parameters& m, const Problem& p);              // (I_rank / N) / Frag_GPU
double T_ParallelCompositing(const Parameters& m, const Problem& p);      // eq 16
double T_Total(double render, double compositing);                        // eq 1
// Streaming (docs/streaming.md), with H the ranks that encode (1 on the root, else those the
// compositor leaves a strip): T_Encode = I_Output / H x T_EncodePixel, and T_Stream = (H - 1)
// x (s + I_Output / H x d_encoded / BW_Node), the root receiving each share in turn.
const CodecCost& codecCost(const Parameters& m, const std::string& codec);  // throws naming the known
double T_Encode(const Parameters& m, const Problem& p, int encoders);
double T_Stream(const Parameters& m, const Problem& p, int encoders);

// Per-stage prediction with vl3's stage names (docs/timing.md maps them to the terms).
struct Prediction {
  double upload = 0, render = 0, readback = 0;                   // T_Render's three terms
  double network = 0;                                            // T_NetworkTransfer
  double compositeUpload = 0, blend = 0, compositeReadback = 0;  // T_GPUCompositing's terms
  double encode = 0, stream = 0;                                 // T_Encode, T_Stream (streaming)
  double volumeRendering() const { return upload + render + readback; }
  double compositingNetwork() const { return network; }
  double compositingRender() const { return compositeUpload + blend + compositeReadback; }
  double streaming() const { return encode + stream; }
  double total() const { return T_Total(volumeRendering(), compositingNetwork() + compositingRender() + streaming()); }
};

// Each predicted stage under its vl3 stage name, in pipeline order: tables, JSON and
// benchmarks list the stages from here.
struct PredictedStage {
  const char* name;
  double Prediction::*seconds;
};
inline constexpr PredictedStage kPredictedStages[] = {{"upload", &Prediction::upload},
                                                      {"render", &Prediction::render},
                                                      {"readback", &Prediction::readback},
                                                      {"network", &Prediction::network},
                                                      {"composite-upload", &Prediction::compositeUpload},
                                                      {"blend", &Prediction::blend},
                                                      {"composite-readback", &Prediction::compositeReadback},
                                                      {"encode", &Prediction::encode},
                                                      {"stream", &Prediction::stream}};

// The model costs a compositor by the exchange its folder declares (core's ExchangeShape, in
// the build's registries, compiled in or not): the paper's gather and direct send, and swap
// rounds beyond it. Throws vl3::Error for a compositor that declares none.
Prediction predict(const Parameters& m, const Problem& p, const std::string& compositor, const Refinements& r);
// The declared exchange, or null.
const ExchangeShape* exchangeShape(const std::string& compositor);
bool modelsCompositor(const std::string& compositor);
// The declared exchange; throws vl3::Error naming the compositor and those the model costs.
const ExchangeShape& requireExchange(const std::string& compositor);
// The compositors the model costs, by kind (gather, direct send, swap rounds), then in their
// folders' order; optionally of some kinds only.
std::vector<std::string> modelledCompositors(const std::vector<ExchangeShape::Kind>& kinds = {});
// Those of `names` the model costs: a compositor that declares no exchange is not predicted.
std::vector<std::string> modelledAmong(const std::vector<std::string>& names);
// The paper's compositors (a gather and a direct send), the default of vl3 model predict.
std::vector<std::string> papersCompositors();

// The messages predict() puts on the network stage's critical path (the root, which also
// gathers): how many latencies, their bytes, and the bytes the root copies within its
// own memory. The exchange fits regress on these, so a fit and the prediction made from
// it count the same messages.
struct MessageTally {
  double count = 0, bytes = 0, localBytes = 0;
};
MessageTally criticalPathMessages(const Parameters& m, const Problem& p, const std::string& compositor,
                                  const Refinements& r);
// Seconds to copy `bytes` within a rank's own warm memory (the root's strip into the
// frame, zeroed when the frame began): with `curve` (copy-curve) from m.localCopyCurve
// where measured, else at BW_LocalCopy, else BW_Pack, else free.
double localCopySeconds(const Parameters& m, double bytes, bool curve);
// Seconds to blend `pixels` under a first layer: pixels / Frag_GPU x T_BlendImages.
double blendSeconds(const Parameters& m, double pixels);
// Seconds of the blend engine's copy of a first layer of `pixels`: with `curve` from
// m.firstLayerCurve where measured, else pixels / Frag_GPU x T_BlendCopy.
double firstLayerCopySeconds(const Parameters& m, double pixels, bool curve);
// The frame-overhead fit of `m` (its T_RenderFixed and marginals) as measured at `lanes`.
LaneRender frameOverheadFit(const Parameters& m, int lanes);
// The oversubscribed refinement's factor at `load` threads per core: 1 up to a load of 1,
// then interpolated in log2(load) between the measured points, the last one held beyond.
double sharingSlowdown(const std::vector<SharingSlowdown>& measured, double load);
// The k of each exchange round of a compositor with swap rounds, by default (none for the
// others). (largestPowerOfTwo, a folding compositor's exchanging ranks, is core's.)
std::vector<int> exchangeRounds(const std::string& compositor, int ranks);

// Fills p.footprints and p.samplesPerRank for `p.N` equal blocks of `geometry` seen by
// `camera` at width x height and a step in voxels, by casting a grid of at most
// 256 x 256 rays against each block's box (the refinements footprint and
// ray-intersection); also sets p.Samples_Ray to the mean samples per hit ray, and for
// active-pixels each footprint's bounding rectangle, the frame's size and the visibility order.
void measureBlockFootprints(Problem& p, const Geometry& geometry, const Camera& camera, int width, int height,
                            double stepVoxels);

// active-pixels: the pixels each rank receives as `compositor` plans its exchange over p's
// active rectangles (p.order front to back): in the fold and in each round, by rank; and the
// pixels the root receives in the gather (serial direct-send: every other rank's rectangle).
// In place, what is read where it lies is not received: `inPlaceGather` holds the gather's
// pixels rank 0 copies from the others instead.
struct PlannedTraffic {
  std::vector<double> fold;
  std::vector<std::vector<double>> rounds;
  double gather = 0;
  double inPlaceGather = 0;
};
PlannedTraffic plannedTraffic(const Problem& p, const std::string& compositor);

// The link `--compress` left unset weighs for `ranks` ranks as the calibration measured it:
// its compositing exchanges nearest that rank count, else its ping-pong BW_Node; 0 when it
// measured neither (then kDefaultLinkBytesPerSecond stands in).
double linkBytesPerSecond(const Parameters& m, int ranks);
// Whether `p`'s partials travel as runs (compress: --compress, nullopt for the model's choice) in
// `wire`: sendsRuns for the transparent share of the footprints' rectangles (dense blocks).
bool predictedRuns(const Parameters& m, const Problem& p, std::optional<bool> compress, WireFormat wire);

// This node's cores (at least 1), and the lanes a rank renders with for a --threads
// value (0: all cores, as the CPU backends do).
int nodeCores();
double lanesPerRank(int threadsFlag);

}  // namespace vl3::model
