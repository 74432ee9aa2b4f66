// The paper's equations as printed, and predict(), which assembles them per stage and
// swaps in each refinement's term where it is switched on (docs/model.md).
#include "vl3/model.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <sstream>
#include <thread>

#include "vl3/compositor.hpp"
#include "vl3/error.hpp"

namespace vl3::model {

double NetworkCurve::oneWaySeconds(double messageBytes) const {
  if (bytes.empty()) return 0.0;
  if (bytes.size() == 1 || messageBytes <= bytes.front())
    return seconds.front() * (bytes.size() == 1 ? std::max(1.0, messageBytes / bytes.front()) : 1.0);
  for (std::size_t i = 1; i < bytes.size(); ++i)
    if (messageBytes <= bytes[i]) {
      const double f = (messageBytes - bytes[i - 1]) / (bytes[i] - bytes[i - 1]);
      return seconds[i - 1] + f * (seconds[i] - seconds[i - 1]);
    }
  // Past the largest measured size: the last segment's bandwidth goes on.
  const std::size_t n = bytes.size();
  const double perByte = (seconds[n - 1] - seconds[n - 2]) / (bytes[n - 1] - bytes[n - 2]);
  return seconds[n - 1] + (messageBytes - bytes[n - 1]) * perByte;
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
                            {"exchange", &Refinements::exchange}};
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

class Assembler {
 public:
  Assembler(const Parameters& m, const Problem& p, const Refinements& r) : m_(m), p_(p), r_(r) {
    if (p.N < 1) fail("model", "the rank count must be at least 1");
    if (r.footprint && p.footprints.size() != static_cast<std::size_t>(p.N))
      fail("model", "the footprint refinement needs one footprint per rank");
    if (r.rayIntersection && p.samplesPerRank.size() != static_cast<std::size_t>(p.N))
      fail("model", "the ray-intersection refinement needs the samples of every rank");
    for (int rank = 0; rank < p.N; ++rank) largestSentShare_ = std::max(largestSentShare_, sentShare(rank));
  }

  // Pixels rank r renders: I_rank, or its block's footprint.
  double renderPixels(int r) const { return r_.footprint ? p_.footprints[static_cast<std::size_t>(r)] : I_rank(p_); }
  // Pixels of each partial image as compositors handle it: the paper's I_rank, or
  // with footprints, the whole frame (vl3's partial images are full frames).
  double framePixels() const { return r_.footprint ? p_.I_Output : I_rank(p_); }
  // Share of a frame's pixels that travel: all of them, or only the active ones.
  double sentShare(int r) const {
    if (!r_.activePixels) return 1.0;
    return std::min(1.0, renderPixels(r) * p_.activeFraction / std::max(1.0, framePixels()));
  }
  double largestSentShare() const { return largestSentShare_; }
  // One-way time of a message: s + bytes / BW_Node, or the measured curve; with packing,
  // the compositor's encoding and decoding of it. `concurrent`: every rank exchanges at
  // once, so with shared cores each gets its share of a core (serial direct-send's
  // root works while the others wait, asleep).
  double message(double bytes, bool concurrent = true) const {
    // The exchange fits come from concurrent exchanges (parallel direct-send); serial
    // direct-send's root receives while the others wait, so it keeps the other terms.
    if (const RankNetwork* measured = concurrent ? exchangeAt(p_.ranksPerNode) : nullptr)
      return measured->s + bytes / measured->BW_Node;
    double alone = r_.networkCurve && !m_.network.empty() ? m_.network.oneWaySeconds(bytes)
                                                          : m_.s + (m_.BW_Node > 0 ? bytes / m_.BW_Node : 0.0);
    if (r_.packing && m_.BW_Pack > 0) alone += bytes / m_.BW_Pack;
    return alone * (concurrent ? contention(1.0) : 1.0);
  }
  // The exchange fit measured at the rank count nearest `ranks` (in log2), if any.
  const RankNetwork* exchangeAt(int ranks) const {
    if (!r_.exchange || m_.exchanges.empty() || ranks < 2) return nullptr;
    const RankNetwork* best = nullptr;
    for (const auto& e : m_.exchanges)
      if (!best || std::abs(std::log2(double(e.ranks) / ranks)) < std::abs(std::log2(double(best->ranks) / ranks)))
        best = &e;
    return best;
  }
  double bus(double bytes) const { return m_.BW_SystemBus > 0 ? bytes / m_.BW_SystemBus : 0.0; }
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
  double blend(double pixels, bool concurrent = true) const {
    return pixels / m_.Frag_GPU * m_.T_BlendImages * (concurrent ? contention(1.0) : 1.0);
  }

  void rendering(Prediction& out) const {
    const double lanes = renderLanes();
    const bool fixed = r_.frameOverhead && m_.T_ProcessSampleMarginal > 0;
    for (int r = 0; r < p_.N; ++r) {  // the slowest rank sets the stage
      const double samples =
          r_.rayIntersection ? p_.samplesPerRank[static_cast<std::size_t>(r)] : renderPixels(r) * p_.Samples_Ray;
      const double work = fixed ? m_.T_RenderFixed + samples / lanes * m_.T_ProcessSampleMarginal +
                                      framePixels() / lanes * m_.T_PixelMarginal
                                : samples / lanes * m_.T_ProcessSample;
      out.render = std::max(out.render, work * contention(lanes));
    }
    out.upload = bus(V_rank(p_) * m_.d_voxel);
    out.readback = m_.renderOnHost ? 0.0 : readbackBus(framePixels() * m_.d_pixel);
  }

  void serial(Prediction& out) const {
    const double image = framePixels() * m_.d_pixel;
    out.network = m_.s;
    for (int r = 1; r < p_.N; ++r) out.network += message(image * sentShare(r), false) - m_.s;
    out.compositeUpload = p_.N * compositeBus(image);
    out.compositeReadback = p_.N * compositeReadbackBus(p_.I_Output * m_.d_pixel);
    out.blend = (r_.serialBlendPerImage ? p_.N : 1) * blend(framePixels(), false);
  }

  void parallel(Prediction& out) const {
    const int n = p_.N;
    const double strip = framePixels() * m_.d_pixel / n;
    out.network = (n - 1) * message(strip * largestSentShare());
    if (r_.gatherToRoot) out.network += gather();
    out.compositeUpload = n * compositeBus(framePixels() * m_.d_pixel / n);
    out.compositeReadback = n * compositeReadbackBus(p_.I_Output * m_.d_pixel / n);
    out.blend = n * blend(framePixels() / n);
  }

  // Rounds of k-way exchanges over a shrinking region, then the gather to rank 0.
  void radix(Prediction& out, const std::vector<int>& factors, int foldedPairs) const {
    double region = framePixels();
    if (foldedPairs > 0) {  // binary swap's fold: one whole image across, blended
      out.network += message(region * m_.d_pixel * largestSentShare());
      out.blend += 2 * blend(region);
      out.compositeUpload += 2 * compositeBus(region * m_.d_pixel);
      out.compositeReadback += compositeReadbackBus(region * m_.d_pixel);
    }
    for (int k : factors) {
      const double piece = region / k;
      out.network += (k - 1) * message(piece * m_.d_pixel * largestSentShare());
      out.blend += k * blend(piece);
      out.compositeUpload += k * compositeBus(piece * m_.d_pixel);
      out.compositeReadback += compositeReadbackBus(piece * m_.d_pixel);
      region = piece;
    }
    out.network += gather();
  }

  double gather() const {
    return p_.N > 1 ? (p_.N - 1) * message(p_.I_Output * m_.d_pixel / p_.N * largestSentShare()) : 0.0;
  }

 private:
  const Parameters& m_;
  const Problem& p_;
  const Refinements& r_;
  double largestSentShare_ = 0;
};

}  // namespace

int nodeCores() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

double lanesPerRank(int threadsFlag) { return threadsFlag > 0 ? threadsFlag : nodeCores(); }

bool modelsCompositor(const std::string& compositor) {
  return compositor == "serial-direct-send" || compositor == "parallel-direct-send" || compositor == "binary-swap" ||
         compositor == "radix-k";
}

Prediction predict(const Parameters& m, const Problem& p, const std::string& compositor, const Refinements& r) {
  if (!modelsCompositor(compositor))
    fail("model", "no model for compositor '" + compositor + "' (modelled: " + kModelledCompositors + ")");
  const Assembler a(m, p, r);
  Prediction out;
  a.rendering(out);
  if (compositor == "serial-direct-send") {
    a.serial(out);
  } else if (compositor == "parallel-direct-send") {
    a.parallel(out);
  } else if (compositor == "binary-swap") {
    int power = 1;
    while (power * 2 <= p.N) power *= 2;
    a.radix(out, std::vector<int>(static_cast<std::size_t>(std::countr_zero(static_cast<unsigned>(power))), 2),
            p.N - power);
  } else {
    a.radix(out, p.radixFactors.empty() ? defaultRadixFactors(p.N) : p.radixFactors, 0);
  }
  return out;
}

}  // namespace vl3::model
