// The paper's equations as printed, and predict(), which assembles them per stage and
// swaps in each refinement's term where it is switched on (docs/model.md).
#include "vl3/model/model.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <iterator>
#include <sstream>
#include <thread>

#include "vl3/compositor.hpp"
#include "vl3/error.hpp"
#include "vl3/exchange_plan.hpp"
#include "vl3/names.hpp"
#include "vl3/registry.hpp"

namespace vl3::model {

double MeasuredCurve::secondsAt(double size) const {
  if (bytes.empty()) return 0.0;
  if (bytes.size() == 1 || size <= bytes.front())
    return seconds.front() * (bytes.size() == 1 ? std::max(1.0, size / bytes.front()) : 1.0);
  for (std::size_t i = 1; i < bytes.size(); ++i)
    if (size <= bytes[i]) {
      const double f = (size - bytes[i - 1]) / (bytes[i] - bytes[i - 1]);
      return seconds[i - 1] + f * (seconds[i] - seconds[i - 1]);
    }
  // Past the largest measured size: the last segment's bandwidth goes on.
  const std::size_t n = bytes.size();
  const double perByte = (seconds[n - 1] - seconds[n - 2]) / (bytes[n - 1] - bytes[n - 2]);
  return seconds[n - 1] + (size - bytes[n - 1]) * perByte;
}

namespace {
struct Named {
  const char* name;
  bool Refinements::*flag;
};
constexpr Named kFlags[] = {{"footprint", &Refinements::footprint},
                            {"ray-intersection", &Refinements::rayIntersection},
                            {"network-curve", &Refinements::networkCurve},
                            {"active-pixels", &Refinements::activePixels},
                            {"shared-cores", &Refinements::sharedCores},
                            {"split-bus", &Refinements::splitBus},
                            {"serial-blend-per-image", &Refinements::serialBlendPerImage},
                            {"gather", &Refinements::gatherToRoot},
                            {"packing", &Refinements::packing},
                            {"frame-overhead", &Refinements::frameOverhead},
                            {"exchange", &Refinements::exchange},
                            {"serial-gather", &Refinements::serialGather},
                            {"upload-fixed", &Refinements::uploadFixed},
                            {"lane-count", &Refinements::laneCount},
                            {"oversubscribed", &Refinements::oversubscribed},
                            {"first-layer-copy", &Refinements::firstLayerCopy},
                            {"shared-blend", &Refinements::sharedBlend},
                            {"copy-curve", &Refinements::copyCurve}};
}  // namespace

Refinements Refinements::all() {
  Refinements r;
  for (const auto& n : kFlags) r.*(n.flag) = true;
  return r;
}

Refinements Refinements::parse(const std::string& list) {
  if (list.empty() || list == "none") return none();
  if (list == "all") return all();
  Refinements r;
  std::stringstream items(list);
  std::string item;
  while (std::getline(items, item, ',')) {
    const auto* found =
        std::find_if(std::begin(kFlags), std::end(kFlags), [&](const Named& n) { return item == n.name; });
    if (found == std::end(kFlags))
      fail("--refine", "unknown refinement '" + item + "' (expected none, all or a list of: " + kRefinementNames + ")");
    r.*(found->flag) = true;
  }
  return r;
}

std::string Refinements::describe() const {
  std::vector<std::string> on;
  for (const auto& n : kFlags)
    if (this->*(n.flag)) on.emplace_back(n.name);
  if (on.empty()) return "none (the paper's model)";
  std::ostringstream names;
  for (std::size_t i = 0; i < on.size(); ++i) names << (i ? "," : "") << on[i];
  return names.str();
}

// ---- Equations (section 4). ----
double V_rank(const Problem& p) { return p.V_Total / p.N; }
double I_rank(const Problem& p) { return p.I_Output / p.N; }
double T_LoadGPU(const Parameters& m, const Problem& p) { return V_rank(p) * m.d_voxel / m.BW_SystemBus; }
double Render_Itr(const Parameters& m, const Problem& p) { return I_rank(p) / m.Frag_GPU; }
double T_GPURender(const Parameters& m, const Problem& p) {
  return Render_Itr(m, p) * p.Samples_Ray * m.T_ProcessSample;
}
double T_ReadBackGPU(const Parameters& m, const Problem& p) { return I_rank(p) * m.d_pixel / m.BW_SystemBus; }
double T_Render(const Parameters& m, const Problem& p) {
  return T_LoadGPU(m, p) + T_GPURender(m, p) + T_ReadBackGPU(m, p);
}
double T_NetworkTransfer(const Parameters& m, const Problem& p) {
  return m.s + (p.N - 1) * I_rank(p) * m.d_pixel / m.BW_Node;
}
double T_LoadToGPU(const Parameters& m, const Problem& p) { return I_rank(p) * m.d_pixel / m.BW_SystemBus; }
double SerialC_Itr(const Parameters& m, const Problem& p) { return I_rank(p) / m.Frag_GPU; }
double T_ReadBackfromGPU(const Parameters& m, const Problem& p) { return p.I_Output * m.d_pixel / m.BW_SystemBus; }
double T_SerialGPUCompositing(const Parameters& m, const Problem& p) {
  return p.N * (T_LoadToGPU(m, p) + T_ReadBackfromGPU(m, p) + SerialC_Itr(m, p) * m.T_BlendImages);
}
double T_SerialCompositing(const Parameters& m, const Problem& p) {
  return T_NetworkTransfer(m, p) + p.N * ((I_rank(p) + p.I_Output) * m.d_pixel / m.BW_SystemBus) +
         SerialC_Itr(m, p) * m.T_BlendImages;
}
double T_NetworkParallel(const Parameters& m, const Problem& p) {
  return (p.N - 1) * m.s + (p.N - 1) * I_rank(p) * m.d_pixel / p.N / m.BW_Node;
}
double T_LoadToGPUParallel(const Parameters& m, const Problem& p) {
  return I_rank(p) * m.d_pixel / (p.N * m.BW_SystemBus);
}
double T_ReadBackfromGPUParallel(const Parameters& m, const Problem& p) {
  return p.I_Output * m.d_pixel / (p.N * m.BW_SystemBus);
}
double ParallelC_Itr(const Parameters& m, const Problem& p) { return I_rank(p) / p.N / m.Frag_GPU; }
double T_ParallelCompositing(const Parameters& m, const Problem& p) {
  return T_NetworkParallel(m, p) +
         p.N * ((I_rank(p) + p.I_Output) * m.d_pixel / (p.N * m.BW_SystemBus) + ParallelC_Itr(m, p) * m.T_BlendImages);
}
double T_Total(double render, double compositing) { return render + compositing; }

// ---- predict(): the same terms per stage, with refinements. ----
namespace {

// The share of the active rectangles' pixels that the footprints cover (1 without both).
double coveredShare(const Problem& p) {
  if (p.activeRects.empty() || p.footprints.size() != p.activeRects.size()) return 1.0;
  double covered = 0, rects = 0;
  for (std::size_t r = 0; r < p.activeRects.size(); ++r) {
    covered += p.footprints[r];
    rects += static_cast<double>(pixelsIn(p.activeRects[r]));
  }
  return rects > 0 ? std::clamp(covered / rects, 0.0, 1.0) : 1.0;
}

// The share of the active rectangles' raw bytes that runs take: as measured, else what the
// footprints cover of them.
double runsShare(const Problem& p) { return p.runsRatio > 0 ? p.runsRatio : coveredShare(p); }

// The fit of `compositor` measured at the rank count nearest `ranks` (in log2), if any.
const RankNetwork* nearestFit(const std::vector<RankNetwork>& fits, int ranks, const std::string& compositor) {
  if (ranks < 2) return nullptr;
  const RankNetwork* best = nullptr;
  for (const auto& e : fits)
    if (e.compositor == compositor &&
        (!best || std::abs(std::log2(double(e.ranks) / ranks)) < std::abs(std::log2(double(best->ranks) / ranks))))
      best = &e;
  return best;
}

class Assembler {
 public:
  Assembler(const Parameters& m, const Problem& p, const Refinements& r, const std::string& compositor)
      : m_(m), p_(p), r_(r), compositor_(compositor) {
    if (p.N < 1) fail("model", "the rank count must be at least 1");
    if (r.footprint && p.footprints.size() != static_cast<std::size_t>(p.N))
      fail("model", "the footprint refinement needs one footprint per rank");
    if (r.rayIntersection && p.samplesPerRank.size() != static_cast<std::size_t>(p.N))
      fail("model", "the ray-intersection refinement needs the samples of every rank");
    if (!p.activeRects.empty() && (p.activeRects.size() != static_cast<std::size_t>(p.N) || p.width < 1 ||
                                   p.height < 1 || (!p.order.empty() && p.order.size() != p.activeRects.size())))
      fail("model", "active rectangles need one per rank, the frame's size, and an order of every rank");
    for (int rank = 0; rank < p.N; ++rank) largestSentShare_ = std::max(largestSentShare_, sentShare(rank));
  }

  const MessageTally& tally() const { return tally_; }

  // Pixels rank r renders: I_rank, or its block's footprint.
  double renderPixels(int r) const { return r_.footprint ? p_.footprints[static_cast<std::size_t>(r)] : I_rank(p_); }
  // Pixels of each partial image as compositors handle it: the paper's I_rank, or
  // with footprints, the whole frame (vl3's partial images are full frames).
  double framePixels() const { return r_.footprint ? p_.I_Output : I_rank(p_); }
  // Without active rectangles, the share of a frame's pixels that travel: all of them, or with
  // active-pixels its footprint's share (with runs, of that the measured ratio).
  double sentShare(int r) const {
    if (!r_.activePixels) return 1.0;
    const double runs = p_.runs && p_.runsRatio > 0 ? p_.runsRatio : 1.0;
    return std::min(1.0, renderPixels(r) * runs / std::max(1.0, framePixels()));
  }
  double largestSentShare() const { return largestSentShare_; }

  // ---- active-pixels with rectangles: the pixels the compositors' plan sends. ----
  bool planned() const { return r_.activePixels && !p_.activeRects.empty(); }
  // Bytes of `pixels` of planned rectangles as they travel: in the wire format, with runs only
  // their share as measured, else the footprints' covered share of the rectangles.
  double plannedBytes(double pixels) const {
    const double share = p_.runs ? runsShare(p_) : 1.0;
    return pixels * share * m_.d_pixel * p_.wireScale;
  }
  PixelRect rectOf(int rank) const { return p_.activeRects[static_cast<std::size_t>(rank)]; }
  // The most any rank receives in the fold and in each round, and the root in the gather.
  struct Traffic {
    double fold = 0;
    std::vector<double> rounds;
    double gather = 0;
    double inPlaceGather = 0;
  };
  // `count` messages of `bytes` each where pixels travel; in place, where they are all read
  // where they lie, none: the barrier the ranks end with costs one latency (inPlaceBarrier).
  double exchangeMessages(double count, double bytes) const {
    return p_.inPlace && bytes <= 0 ? 0.0 : messages(count, bytes);
  }
  // With exchange, rank 0's wait measured in place at the nearest rank count: the ranks that
  // share its cores finish their rows while it waits.
  double inPlaceBarrier() const {
    if (!p_.inPlace) return 0.0;
    if (const RankNetwork* wait = r_.exchange ? nearest(m_.exchanges, p_.ranksPerNode, kInPlaceWait) : nullptr) {
      tally_.count += 1;
      return wait->s;
    }
    return messages(1, 0.0);
  }
  Traffic busiest() const {
    const PlannedTraffic planned = plannedTraffic(p_, compositor_);
    Traffic traffic{
        *std::max_element(planned.fold.begin(), planned.fold.end()), {}, planned.gather, planned.inPlaceGather};
    for (const auto& round : planned.rounds) traffic.rounds.push_back(*std::max_element(round.begin(), round.end()));
    return traffic;
  }
  // One-way time of a message: s + bytes / BW_Node, or the measured curve; with packing,
  // the compositor's encoding and decoding of it. `concurrent`: every rank exchanges at
  // once, so with shared cores each gets its share of a core (serial direct-send's
  // root works while the others wait, asleep).
  double message(double bytes, bool concurrent = true) const {
    // The exchange fits come from concurrent exchanges (parallel direct-send); serial
    // direct-send's root receives while the others wait, so it keeps the other terms.
    if (const RankNetwork* measured = concurrent ? exchangeAt(p_.ranksPerNode) : nullptr)
      return measured->s + bytes / measured->BW_Node;
    double alone = r_.networkCurve && !m_.network.empty() ? m_.network.secondsAt(bytes)
                                                          : m_.s + (m_.BW_Node > 0 ? bytes / m_.BW_Node : 0.0);
    if (r_.packing && m_.BW_Pack > 0) alone += bytes / m_.BW_Pack;
    return alone * (concurrent ? contention(1.0) : 1.0);
  }
  // `count` messages of `bytes` each on the critical path, tallied for the exchange fits.
  double messages(double count, double bytes, bool concurrent = true) const {
    tally_.count += count;
    tally_.bytes += count * bytes;
    return count > 0 ? count * message(bytes, concurrent) : 0.0;
  }
  // Bytes the root copies within its own memory (its strip into the frame).
  double localCopy(double bytes) const {
    tally_.localBytes += bytes;
    return r_.packing ? localCopySeconds(m_, bytes, r_.copyCurve) : 0.0;
  }
  // The exchange fit measured at the rank count nearest `ranks` (in log2), if any.
  // This compositor's own fit where the calibration has one at that rank count (it has
  // none at 2, where every exchanging compositor sends the same), else the shared one.
  const RankNetwork* exchangeAt(int ranks) const { return r_.exchange ? measuredExchangeAt(ranks) : nullptr; }
  const RankNetwork* measuredExchangeAt(int ranks) const {
    const RankNetwork* shared = nearest(m_.exchanges, ranks, "");
    const RankNetwork* own = nearest(m_.exchanges, ranks, compositor_);
    return own && (!shared || own->ranks == shared->ranks) ? own : shared;
  }
  const RankNetwork* gatherAt(int ranks) const { return r_.serialGather ? nearest(m_.gathers, ranks, "") : nullptr; }
  static const RankNetwork* nearest(const std::vector<RankNetwork>& fits, int ranks, const std::string& compositor) {
    return nearestFit(fits, ranks, compositor);
  }
  double bus(double bytes) const { return m_.BW_SystemBus > 0 ? bytes / m_.BW_SystemBus : 0.0; }
  // Loading a block: over the bus, or with upload-fixed a fixed cost plus the marginal
  // bandwidth. A host backend loads on the node's cores, all of them at once (the macro
  // cells are built on every core), and every rank loads at the same time.
  double upload(double bytes) const {
    const bool fixed = r_.uploadFixed && m_.BW_UploadMarginal > 0;
    const double alone = fixed ? m_.T_UploadFixed + bytes / m_.BW_UploadMarginal : bus(bytes);
    return alone * (m_.renderOnHost ? contention(m_.cores) : 1.0);
  }
  double readbackBus(double bytes) const {
    return r_.splitBus && m_.BW_Readback > 0 ? bytes / m_.BW_Readback : bus(bytes);
  }
  // The compositing terms' transfers (eqs 9, 10, 14, 15): none when blending on the host.
  double compositeBus(double bytes) const { return m_.compositeOnHost ? 0.0 : bus(bytes); }
  double compositeReadbackBus(double bytes) const { return m_.compositeOnHost ? 0.0 : readbackBus(bytes); }
  // Slowdown when the ranks of one node ask for more lanes than it has cores.
  double contention(double lanes) const {
    if (!r_.sharedCores || m_.cores <= 0) return 1.0;
    return std::max(1.0, p_.ranksPerNode * lanes / m_.cores);
  }
  double renderLanes() const { return r_.sharedCores && p_.threadsPerRank > 0 ? p_.threadsPerRank : m_.Frag_GPU; }
  double blend(double pixels) const { return blendSeconds(m_, pixels); }
  // `layers` pieces of `pixels` blended into one: with first-layer-copy, the blend engine
  // copies the first (the rank's own image, long out of cache) and blends the others under
  // it; with shared-blend, at the slowdown compositing measured at this rank count (ranks
  // that outnumber the cores blend while others work). Otherwise one blend per layer.
  double blendLayers(int layers, double pixels) const {
    const double copy = r_.firstLayerCopy ? firstLayerCopySeconds(m_, pixels, r_.copyCurve) : 0.0;
    const double alone = copy > 0 ? copy + (layers - 1) * blend(pixels) : layers * blend(pixels);
    return alone * blendFactor();
  }
  double blendFactor() const {
    if (!r_.sharedBlend) return 1.0;
    // In place a strip's blend reads the others' memory: the factor measured in place, where
    // there is one (parallel direct-send's; serial direct-send's root keeps its gathers').
    const bool gather = requireExchange(compositor_).kind == ExchangeShape::Kind::Gather;
    const RankNetwork* inPlace = p_.inPlace && !gather ? nearest(m_.exchanges, p_.ranksPerNode, kInPlaceWait) : nullptr;
    const RankNetwork* fit = inPlace  ? inPlace
                             : gather ? nearest(m_.gathers, p_.ranksPerNode, "")
                                      : measuredExchangeAt(p_.ranksPerNode);
    return fit && fit->blendFactor > 0 ? fit->blendFactor : 1.0;
  }

  // When the slowest rank finishes. With shared cores, the ranks of a node (consecutive
  // ranks, as mpiexec places them) share its cores fairly: while k of them still work,
  // each runs at min(1, cores / (k x lanes)) of its speed, so a rank with less work frees
  // its share for the others. Equal work gives work x ranks x lanes / cores.
  double slowestRank(const std::vector<double>& work, double lanes) const {
    if (!r_.sharedCores || m_.cores <= 0) return *std::max_element(work.begin(), work.end());
    const std::size_t perNode = static_cast<std::size_t>(std::max(1, p_.ranksPerNode));
    double slowest = 0;
    for (std::size_t first = 0; first < work.size(); first += perNode) {
      std::vector<double> node(work.begin() + static_cast<std::ptrdiff_t>(first),
                               work.begin() + static_cast<std::ptrdiff_t>(std::min(work.size(), first + perNode)));
      std::sort(node.begin(), node.end());
      double clock = 0, done = 0;
      for (std::size_t i = 0; i < node.size(); ++i) {
        const double speed = std::min(1.0, m_.cores / (static_cast<double>(node.size() - i) * lanes));
        clock += (node[i] - done) / speed;
        done = node[i];
      }
      slowest = std::max(slowest, clock);
    }
    return slowest;
  }

  // The render fit for this rank's lanes: measured at that thread count (lane-count),
  // else the frame-overhead fit at Frag_GPU lanes.
  LaneRender renderFit(double lanes) const {
    const LaneRender fit = frameOverheadFit(m_, static_cast<int>(m_.Frag_GPU));
    if (!r_.laneCount) return fit;
    for (const auto& measured : m_.renderByLanes)
      if (measured.lanes == static_cast<int>(std::lround(lanes)) && measured.T_ProcessSampleMarginal > 0)
        return measured;
    return fit;
  }

  void rendering(Prediction& out) const {
    const double lanes = renderLanes();
    const bool fixed = r_.frameOverhead && m_.T_ProcessSampleMarginal > 0;
    const LaneRender fit = renderFit(lanes);
    std::vector<double> work;  // each rank's render on its own lanes
    for (int r = 0; r < p_.N; ++r) {
      const double samples =
          r_.rayIntersection ? p_.samplesPerRank[static_cast<std::size_t>(r)] : renderPixels(r) * p_.Samples_Ray;
      work.push_back(fixed
                         ? fit.T_RenderFixed + samples / lanes * fit.T_ProcessSampleMarginal +
                               renderPixels(r) / lanes * fit.T_PixelMarginal + V_rank(p_) / lanes * fit.T_VoxelMarginal
                         : samples / lanes * m_.T_ProcessSample);
    }
    out.render = slowestRank(work, lanes);
    if (r_.oversubscribed && r_.sharedCores && m_.cores > 0)
      out.render *= sharingSlowdown(m_.oversubscribed, p_.ranksPerNode * lanes / m_.cores);
    out.upload = upload(V_rank(p_) * m_.d_voxel);
    out.readback = m_.renderOnHost ? 0.0 : readbackBus(framePixels() * m_.d_pixel);
  }

  void serial(Prediction& out) const {
    const double image = framePixels() * m_.d_pixel * p_.wireScale;
    // The paper's eq. 8: one latency, then every other rank's image in turn; with
    // serial-gather, at the latency and bandwidth measured for these runs.
    // In place nothing travels: the root blends each image where it lies.
    const RankNetwork* measured = gatherAt(p_.ranksPerNode);
    if (!p_.inPlace) {
      out.network = measured ? measured->s : m_.s;
      tally_.count = 1;
      for (int r = 1; r < p_.N; ++r) {
        const double bytes = planned() ? plannedBytes(static_cast<double>(pixelsIn(rectOf(r)))) : image * sentShare(r);
        out.network += measured ? bytes / measured->BW_Node : message(bytes, false) - m_.s;
        tally_.bytes += bytes;
      }
    }
    out.compositeUpload = p_.N * compositeBus(image);
    out.compositeReadback = p_.N * compositeReadbackBus(p_.I_Output * m_.d_pixel);
    out.blend = r_.serialBlendPerImage ? blendLayers(p_.N, framePixels()) : blend(framePixels());
    out.network += inPlaceBarrier();
  }

  void parallel(Prediction& out) const {
    const int n = p_.N;
    const double strip = framePixels() * m_.d_pixel * p_.wireScale / n;
    if (planned()) {
      const Traffic traffic = busiest();
      out.network = exchangeMessages(n - 1, plannedBytes(traffic.rounds.front()) / std::max(1, n - 1));
      if (r_.gatherToRoot && !streamsShares()) out.network += gather(traffic);
      out.network += inPlaceBarrier();
    } else {
      out.network = messages(n - 1, strip * largestSentShare());
      if (r_.gatherToRoot && !streamsShares()) out.network += gather();
    }
    out.compositeUpload = n * compositeBus(framePixels() * m_.d_pixel / n);
    out.compositeReadback = n * compositeReadbackBus(p_.I_Output * m_.d_pixel / n);
    out.blend = blendLayers(n, framePixels() / n);
  }

  // Rounds of k-way exchanges over a shrinking region, then the gather to rank 0.
  void radix(Prediction& out, const std::vector<int>& factors, int foldedPairs) const {
    double region = framePixels();
    const Traffic traffic = planned() ? busiest() : Traffic{};
    if (foldedPairs > 0) {  // binary swap's fold: one whole image across, blended
      out.network += exchangeMessages(
          1, planned() ? plannedBytes(traffic.fold) : region * m_.d_pixel * p_.wireScale * largestSentShare());
      out.blend += blendLayers(2, region);
      out.compositeUpload += 2 * compositeBus(region * m_.d_pixel);
      out.compositeReadback += compositeReadbackBus(region * m_.d_pixel);
    }
    for (std::size_t round = 0; round < factors.size(); ++round) {
      const int k = factors[round];
      const double piece = region / k;
      out.network += exchangeMessages(k - 1, planned() ? plannedBytes(traffic.rounds[round]) / std::max(1, k - 1)
                                                       : piece * m_.d_pixel * p_.wireScale * largestSentShare());
      out.blend += blendLayers(k, piece);
      out.compositeUpload += k * compositeBus(piece * m_.d_pixel);
      out.compositeReadback += compositeReadbackBus(piece * m_.d_pixel);
      region = piece;
    }
    if (!streamsShares()) out.network += planned() ? gather(traffic) : gather();
    out.network += inPlaceBarrier();
  }

  // Each rank's share encoded where it is and the pieces gathered (T_Encode, T_Stream); the
  // strips then never travel raw. On the root alone after the gather: `encoders` 1.
  void streaming(Prediction& out, int encoders) const {
    if (p_.codec.empty()) return;
    out.encode = T_Encode(m_, p_, encoders) / encodeLanes(encoders);
    if (encoders > 1)
      out.stream = (encoders - 1) * message(p_.I_Output / encoders * codecCost(m_, p_.codec).d_encoded, false);
  }
  bool streamsShares() const { return !p_.codec.empty() && !p_.encodeOnRoot; }
  // Cores a rank encodes on: one (T_EncodePixel's), or with shared-cores its threads, as many as
  // its share of the node's cores among the ranks that encode (a fraction when they outnumber
  // the cores; all of them for the root alone).
  double encodeLanes(int encoders) const {
    if (!r_.sharedCores || m_.cores <= 0) return 1.0;
    return std::min(renderLanes(), static_cast<double>(m_.cores) / std::clamp(p_.ranksPerNode, 1, encoders));
  }

  // Every other rank's strip to the root, and the root's own strip copied into the frame
  // (at N = 1 the whole image).
  double gather() const {
    const double strip = p_.I_Output * m_.d_pixel * p_.wireScale / p_.N;
    return messages(p_.N - 1, strip * largestSentShare()) + localCopy(strip);
  }
  // The planned gather: the root receives each other holder's active part of its strip in turn,
  // in as many pieces as the strip's rows make (gatherPieces).
  // In place, the root copies the others' active rows from where they lie, in float32.
  double gather(const Traffic& traffic) const {
    const double strip = p_.I_Output * m_.d_pixel * p_.wireScale / p_.N;
    if (p_.inPlace) return localCopy(strip + traffic.inPlaceGather * m_.d_pixel);
    const double count = (p_.N - 1) * gatherPieces({0, p_.height / p_.N});
    return messages(count, count > 0 ? plannedBytes(traffic.gather) / count : 0.0) + localCopy(strip);
  }

 private:
  const Parameters& m_;
  const Problem& p_;
  const Refinements& r_;
  const std::string& compositor_;
  double largestSentShare_ = 0;
  mutable MessageTally tally_;
};

}  // namespace

double localCopySeconds(const Parameters& m, double bytes, bool curve) {
  if (curve && !m.localCopyCurve.empty()) return m.localCopyCurve.secondsAt(bytes);
  if (m.BW_LocalCopy > 0) return bytes / m.BW_LocalCopy;
  return m.BW_Pack > 0 ? bytes / m.BW_Pack : 0.0;  // calibrations from before BW_LocalCopy
}

double blendSeconds(const Parameters& m, double pixels) { return pixels / m.Frag_GPU * m.T_BlendImages; }

double firstLayerCopySeconds(const Parameters& m, double pixels, bool curve) {
  if (curve && !m.firstLayerCurve.empty()) return m.firstLayerCurve.secondsAt(pixels * m.d_pixel);
  return pixels / m.Frag_GPU * m.T_BlendCopy;
}

std::vector<int> exchangeRounds(const std::string& compositor, int ranks) {
  const ExchangeShape& shape = requireExchange(compositor);
  return shape.kind == ExchangeShape::Kind::SwapRounds ? shape.rounds(ranks) : std::vector<int>{};
}

double linkBytesPerSecond(const Parameters& m, int ranks) {
  if (const RankNetwork* measured = nearestFit(m.exchanges, std::max(2, ranks), ""); measured && measured->BW_Node > 0)
    return measured->BW_Node;
  return std::max(0.0, m.BW_Node);
}

bool predictedRuns(const Parameters& m, const Problem& p, std::optional<bool> compress, WireFormat wire) {
  CompositeOptions options;
  options.compress = compress.value_or(false);
  options.compressAuto = !compress.has_value();
  options.wire = wire;
  const double link = linkBytesPerSecond(m, p.N);
  options.linkBytesPerSecond = link > 0 ? link : kDefaultLinkBytesPerSecond;
  options.runsSecondsPerPixel = kRunsSecondsPerPixel;
  return sendsRuns(options, 1.0 - runsShare(p));
}

int nodeCores() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

double lanesPerRank(int threadsFlag) { return threadsFlag > 0 ? threadsFlag : nodeCores(); }

const ExchangeShape* exchangeShape(const std::string& compositor) {
  return findExchange(builtinRegistries().exchanges, compositor);
}

bool modelsCompositor(const std::string& compositor) { return exchangeShape(compositor) != nullptr; }

const ExchangeShape& requireExchange(const std::string& compositor) {
  if (const ExchangeShape* shape = exchangeShape(compositor)) return *shape;
  fail("model", "no model for compositor '" + compositor + "' (modelled: " + joinedNames(modelledCompositors()) + ")");
}

std::vector<std::string> modelledCompositors(const std::vector<ExchangeShape::Kind>& kinds) {
  // By kind (the paper's gather and direct-send first), then in their folders' order.
  std::vector<const ExchangeShape*> shapes;
  for (const ExchangeShape& shape : builtinRegistries().exchanges)
    if (kinds.empty() || std::find(kinds.begin(), kinds.end(), shape.kind) != kinds.end()) shapes.push_back(&shape);
  std::stable_sort(shapes.begin(), shapes.end(), [](const auto* a, const auto* b) { return a->kind < b->kind; });
  std::vector<std::string> names;
  for (const ExchangeShape* shape : shapes) names.push_back(shape->compositor);
  return names;
}

std::vector<std::string> modelledAmong(const std::vector<std::string>& names) {
  std::vector<std::string> modelled;
  std::copy_if(names.begin(), names.end(), std::back_inserter(modelled), modelsCompositor);
  return modelled;
}

std::vector<std::string> papersCompositors() {
  return modelledCompositors({ExchangeShape::Kind::Gather, ExchangeShape::Kind::DirectSend});
}

const CodecCost& codecCost(const Parameters& m, const std::string& codec) {
  for (const auto& cost : m.codecs)
    if (cost.codec == codec) return cost;
  std::string known;
  for (const auto& cost : m.codecs) {
    if (!known.empty()) known += ", ";  // apart: GCC 12 warns wrongly of overlap in "" + string
    known += cost.codec;
  }
  fail("--codec", "the machine description has no cost for '" + codec + "' (it has: " +
                      (known.empty() ? std::string("none; vl3 model calibrate measures them") : known) + ")");
}

double T_Encode(const Parameters& m, const Problem& p, int encoders) {
  return p.I_Output / std::max(1, encoders) * codecCost(m, p.codec).T_EncodePixel;
}

double T_Stream(const Parameters& m, const Problem& p, int encoders) {
  if (encoders <= 1) return 0.0;
  const double bytes = p.I_Output / encoders * codecCost(m, p.codec).d_encoded;
  return (encoders - 1) * (m.s + (m.BW_Node > 0 ? bytes / m.BW_Node : 0.0));
}

LaneRender frameOverheadFit(const Parameters& m, int lanes) {
  return {lanes, m.T_RenderFixed, m.T_ProcessSampleMarginal, m.T_PixelMarginal, m.T_VoxelMarginal};
}

double sharingSlowdown(const std::vector<SharingSlowdown>& measured, double load) {
  if (measured.empty() || load <= 1.0) return 1.0;
  std::vector<SharingSlowdown> points{{1.0, 1.0}};
  for (const auto& point : measured)
    if (point.load > 1.0 && point.factor > 0) points.push_back(point);
  std::sort(points.begin(), points.end(), [](const auto& a, const auto& b) { return a.load < b.load; });
  for (std::size_t i = 1; i < points.size(); ++i)
    if (load <= points[i].load) {
      const double f = std::log2(load / points[i - 1].load) / std::log2(points[i].load / points[i - 1].load);
      return points[i - 1].factor + f * (points[i].factor - points[i - 1].factor);
    }
  return points.back().factor;
}

namespace {
// Each round's k for p's ranks as `shape` exchanges them: one round of N for direct-send; after
// a fold, the rounds of the power of two left; else --radix-k's factors where given.
std::vector<int> exchangeFactors(const ExchangeShape& shape, const Problem& p) {
  if (shape.kind == ExchangeShape::Kind::DirectSend) return {p.N};
  if (shape.foldsToPowerOfTwo) return shape.rounds(largestPowerOfTwo(p.N));
  return p.radixFactors.empty() ? shape.rounds(p.N) : p.radixFactors;
}
}  // namespace

PlannedTraffic plannedTraffic(const Problem& p, const std::string& compositor) {
  const ExchangeShape& shape = requireExchange(compositor);
  const auto n = static_cast<std::size_t>(p.N);
  if (p.activeRects.size() != n || p.width < 1 || p.height < 1)
    fail("model", "planned traffic needs one active rectangle per rank and the frame's size");
  PlannedTraffic traffic{std::vector<double>(n, 0.0), {}, 0.0};
  auto pixels = [](const PixelRect& rect) { return static_cast<double>(pixelsIn(rect)); };
  if (shape.kind == ExchangeShape::Kind::Gather) {  // every other rank's rectangle to the root
    if (!p.inPlace)                                 // in place the root blends each where it lies
      for (std::size_t r = 1; r < n; ++r) traffic.gather += pixels(p.activeRects[r]);
    return traffic;
  }
  std::vector<int> front = p.order;
  if (front.empty())
    for (int r = 0; r < p.N; ++r) front.push_back(r);
  // The fold: each pair's back sends its rectangle to its front, which holds both after.
  std::vector<PixelRect> byRank = p.activeRects;
  const Fold fold = shape.foldsToPowerOfTwo ? planFold(front) : Fold{{}, front};
  std::vector<bool> holdsBlend(n, false);  // a fold's fronts: their first round travels even in place
  for (const auto& [to, from] : fold.pairs) {
    holdsBlend[static_cast<std::size_t>(to)] = true;
    if (!p.inPlace) traffic.fold[static_cast<std::size_t>(to)] = pixels(byRank[static_cast<std::size_t>(from)]);
    byRank[static_cast<std::size_t>(to)] =
        unite(byRank[static_cast<std::size_t>(to)], byRank[static_cast<std::size_t>(from)]);
  }
  const std::vector<int>& ranks = fold.remaining;
  std::vector<PixelRect> rects;
  for (int rank : ranks) rects.push_back(byRank[static_cast<std::size_t>(rank)]);
  const std::vector<int> factors = exchangeFactors(shape, p);
  const ExchangePlan plan = planExchange(factors, rects, p.width, p.height);
  const auto sends = [&](std::size_t round) -> std::function<bool(int)> {
    if (!p.inPlace || round > 0) return {};
    return
        [&](int position) { return holdsBlend[static_cast<std::size_t>(ranks[static_cast<std::size_t>(position)])]; };
  };
  for (std::size_t round = 0; round < factors.size(); ++round) {
    traffic.rounds.emplace_back(n, 0.0);
    for (std::size_t pos = 0; pos < ranks.size(); ++pos)
      traffic.rounds.back()[static_cast<std::size_t>(ranks[pos])] =
          pixelsReceived(plan, factors, static_cast<int>(round), static_cast<int>(pos), p.width, sends(round));
  }
  for (std::size_t pos = 0; pos < ranks.size(); ++pos)
    if (ranks[pos] != 0) (p.inPlace ? traffic.inPlaceGather : traffic.gather) += pixels(plan.rects.back()[pos]);
  return traffic;
}

namespace {
Prediction assemble(const Assembler& a, const Problem& p, const std::string& compositor) {
  const ExchangeShape& shape = requireExchange(compositor);
  Prediction out;
  a.rendering(out);
  int holders = p.N;  // the ranks left holding a strip of the final image
  switch (shape.kind) {
    case ExchangeShape::Kind::Gather:
      a.serial(out);
      holders = 1;
      break;
    case ExchangeShape::Kind::DirectSend:
      a.parallel(out);
      break;
    case ExchangeShape::Kind::SwapRounds:
      a.radix(out, exchangeFactors(shape, p), shape.foldsToPowerOfTwo ? p.N - largestPowerOfTwo(p.N) : 0);
      if (shape.foldsToPowerOfTwo) holders = largestPowerOfTwo(p.N);
      break;
  }
  a.streaming(out, p.encodeOnRoot ? 1 : holders);
  return out;
}
}  // namespace

Prediction predict(const Parameters& m, const Problem& p, const std::string& compositor, const Refinements& r) {
  return assemble(Assembler(m, p, r, compositor), p, compositor);
}

MessageTally criticalPathMessages(const Parameters& m, const Problem& p, const std::string& compositor,
                                  const Refinements& r) {
  const Assembler a(m, p, r, compositor);
  assemble(a, p, compositor);
  return a.tally();
}

}  // namespace vl3::model
