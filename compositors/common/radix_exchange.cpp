// Radix-k exchange and the power-of-two fold, planned alike on every rank (planExchange); each
// round's blend sends the next round's pieces, or the gather's, as soon as they are done.
#include "radix_exchange.hpp"

#include <algorithm>
#include <cstring>

#include "vl3/error.hpp"

namespace vl3::compositing {
namespace {
constexpr int kRoundTag = 100;
constexpr int kFoldTag = 90;

int indexOf(const std::vector<int>& ranks, int rank) {
  const auto it = std::find(ranks.begin(), ranks.end(), rank);
  return it == ranks.end() ? -1 : static_cast<int>(it - ranks.begin());
}

}  // namespace

void StripCompositor::fold(Communicator& comm, const Fold& plan, std::vector<PixelRect>& rects, Held& held, int width,
                           const Wire& wire, const CompositeOptions& options, StageTimer& timer) {
  const Rows all = held.rows;
  for (const auto& [front, back] : plan.pairs) {
    const PixelRect backRect = rects[static_cast<std::size_t>(back)];
    auto& frontRect = rects[static_cast<std::size_t>(front)];
    const PixelRect joined = unite(frontRect, backRect);
    const bool inPlace = options.inPlace.on();  // the back rank's partial read where it lies
    if (comm.rank() == back && !inPlace) {
      auto network = timer.measure(stage::network);
      sendPiece(comm, front, kFoldTag, held, all, width, wire, workspace_.single, timer);
      comm.flush();
    } else if (comm.rank() == front) {
      Piece behind;
      if (inPlace) {
        behind = inPlacePiece(options.inPlace.partials.at(static_cast<std::size_t>(back)), backRect, all, width, timer);
      } else {
        auto network = timer.measure(stage::network);
        behind = receivePiece(comm, back, kFoldTag, all, backRect, width, workspace_.received);
      }
      workspace_.folded.resize(static_cast<std::size_t>(all.count()) * static_cast<std::size_t>(width));
      blendPieces({pieceOf(held, all, width), behind}, all, all, width, workspace_.folded.data(), options, timer);
      held = {all, workspace_.folded.data(), joined};
    }
    frontRect = joined;
  }
}

RegionResult StripCompositor::exchange(Communicator& comm, const Image& partial, const std::vector<int>& order,
                                       const CompositeOptions& options, StageTimer& timer, bool gathered, Rgba* frame) {
  const int width = partial.width();
  const Wire wire = wireOf(options, partial.transparentShare());
  Workspace& ws = workspace_;
  std::vector<PixelRect> rects;
  {
    auto network = timer.measure(stage::network);
    rects = activeRects(comm, partial.active());
  }
  RegionResult result;
  Held held{{0, partial.height()}, partial.pixels().data(), partial.active()};
  const Fold folding = foldsToPowerOfTwo() ? planFold(order) : Fold{{}, order};
  fold(comm, folding, rects, held, width, wire, options, timer);
  const std::vector<int>& active = folding.remaining;
  const std::vector<int> factors = rounds(static_cast<int>(active.size()), options);
  long product = 1;
  for (int k : factors) product *= k;
  if (product != static_cast<long>(active.size()))
    throw Error("compositing: radix-k factors multiply to " + std::to_string(product) + ", not the " +
                std::to_string(active.size()) + " compositing ranks");
  std::vector<PixelRect> start;
  for (int rank : active) start.push_back(rects[static_cast<std::size_t>(rank)]);
  const ExchangePlan plan = planExchange(factors, start, width, partial.height());
  const std::size_t last = factors.size();
  for (std::size_t p = 0; p < active.size(); ++p)
    result.holdings.push_back({active[p], plan.rows[last][p], plan.rects[last][p]});
  const int position = indexOf(active, comm.rank());
  if (position < 0) return result;
  const auto pos = static_cast<std::size_t>(position);
  result.holds = true;
  // In place: the first round reads the others' partials where they lie (all but a fold's
  // fronts, whose blend is their own), and the last round leaves the rows in this rank's strip
  // area, where rank 0 reads them: nothing is gathered.
  const bool inPlace = options.inPlace.on();
  std::vector<bool> holdsPartial(static_cast<std::size_t>(comm.size()), true);
  for (const auto& pair : folding.pairs) holdsPartial[static_cast<std::size_t>(pair.front)] = false;
  const auto readInPlace = [&](std::size_t round, int rank) {
    return inPlace && round == 0 && holdsPartial[static_cast<std::size_t>(rank)];
  };
  if (inPlace && gathered && comm.rank() != 0) frame = options.inPlace.strips.at(static_cast<std::size_t>(comm.rank()));

  // Round r's pieces of `from` to the other members, rows `rows` of it (the whole of it, or one
  // of the next round's pieces as soon as it is blended).
  auto sendToGroup = [&](std::size_t round, const Held& from, int index) {
    const ExchangeGroup group = exchangeGroupOf(factors, static_cast<int>(round), position);
    if (index == group.member || readInPlace(round, comm.rank())) return;
    auto& slots = ws.outgoing[round % 2];
    slots.resize(group.positions.size());
    const int to = active[static_cast<std::size_t>(group.positions[static_cast<std::size_t>(index)])];
    const Rows piece = splitRows(from.rows, factors[round], index);
    auto network = timer.measure(stage::network);
    sendPiece(comm, to, kRoundTag + static_cast<int>(round), from, piece, width, wire,
              slots[static_cast<std::size_t>(index)], timer);
  };
  if (!factors.empty())
    for (int i = 0; i < factors[0]; ++i) sendToGroup(0, held, i);
  for (std::size_t round = 0; round < factors.size(); ++round) {
    const ExchangeGroup group = exchangeGroupOf(factors, static_cast<int>(round), position);
    const Rows mine = plan.rows[round + 1][pos];
    std::vector<Piece> pieces(group.positions.size());
    ws.incoming.resize(std::max(ws.incoming.size(), pieces.size()));
    {
      auto network = timer.measure(stage::network);
      for (std::size_t i = 0; i < pieces.size(); ++i) {
        if (static_cast<int>(i) == group.member) continue;
        const auto from = static_cast<std::size_t>(group.positions[i]);
        pieces[i] =
            readInPlace(round, active[from])
                ? inPlacePiece(options.inPlace.partials.at(static_cast<std::size_t>(active[from])),
                               plan.rects[round][from], mine, width, timer)
                : receivePiece(comm, active[from], kRoundTag + static_cast<int>(round), mine,
                               intersect(plan.rects[round][from], rowsRect(mine, width)), width, ws.incoming[i]);
      }
      comm.flush();  // this round's sends are in: their buffers may be written again
    }
    pieces[static_cast<std::size_t>(group.member)] = pieceOf(held, mine, width);
    // The last round on a rank with the frame blends into the frame's rows: no copy after.
    const bool lastRound = round + 1 == factors.size(), intoFrame = frame && lastRound;
    auto& buffer = ws.blended[round % 2];
    if (!intoFrame) buffer.resize(static_cast<std::size_t>(mine.count()) * static_cast<std::size_t>(width));
    Rgba* out = intoFrame ? frame + static_cast<std::ptrdiff_t>(mine.begin) * width : buffer.data();
    const Held next{mine, out, plan.rects[round + 1][pos]};
    // Blended piece by piece of the next round's split, each sent as soon as it is done; after
    // the last round, piece by piece of the gather to rank 0.
    const bool toRoot = lastRound && gathered && comm.rank() != 0 && !inPlace;
    const int nextK = !lastRound ? factors[round + 1] : toRoot ? gatherPieces(mine) : 1;
    if (toRoot) ws.gathering.resize(static_cast<std::size_t>(nextK));
    for (int c = 0; c < nextK; ++c) {
      blendPieces(pieces, mine, splitRows(mine, nextK, c), width, out, options, timer);
      if (!lastRound && nextK > 1) sendToGroup(round + 1, next, c);
      if (!toRoot) continue;
      auto network = timer.measure(stage::network);
      sendPiece(comm, 0, kGatherTag, next, splitRows(mine, nextK, c), width, wire,
                ws.gathering[static_cast<std::size_t>(c)], timer);
    }
    held = next;
    result.buffer = intoFrame ? -1 : static_cast<int>(round % 2);
    result.inFrame = intoFrame;
  }
  result.held = held;
  return result;
}

void StripCompositor::composite(Communicator& comm, const Image& partial, const std::vector<int>& order,
                                const CompositeOptions& options, Image& result, StageTimer& timer) {
  const int width = partial.width();
  if (comm.rank() == 0) sizeFrame(result, width, partial.height());
  const bool inPlace = options.inPlace.on();
  const auto mine =
      exchange(comm, partial, order, options, timer, true, comm.rank() == 0 ? result.pixels().data() : nullptr);
  if (comm.rank() != 0) {  // its strip went to rank 0 as its last round blended it
    {
      auto network = timer.measure(stage::network);
      comm.flush();
    }
    if (inPlace) waitForEveryRank(comm, timer);
    return;
  }
  if (inPlace) waitForEveryRank(comm, timer);  // every holder's rows are in its strip area
  const Rows all{0, partial.height()};
  for (const Holding& holding : mine.holdings) {
    if (holding.rows.count() == 0 || (holding.rank == 0 && mine.inFrame)) continue;
    if (holding.rank == 0) {
      blendPieces({pieceOf(mine.held, holding.rows, width)}, all, holding.rows, width, result.pixels().data(), options,
                  timer);
      continue;
    }
    if (inPlace) {
      const Rgba* strip = options.inPlace.strips.at(static_cast<std::size_t>(holding.rank));
      blendPieces({inPlacePiece(strip, holding.active, holding.rows, width, timer)}, all, holding.rows, width,
                  result.pixels().data(), options, timer);
      continue;
    }
    const int pieces = gatherPieces(holding.rows);
    for (int c = 0; c < pieces; ++c) {
      const Rows rows = splitRows(holding.rows, pieces, c);
      Piece piece;
      {
        auto network = timer.measure(stage::network);
        piece = receivePiece(comm, holding.rank, kGatherTag, rows, intersect(holding.active, rowsRect(rows, width)),
                             width, workspace_.received);
      }
      blendPieces({piece}, all, rows, width, result.pixels().data(), options, timer);
    }
  }
}

void StripCompositor::compositeShare(Communicator& comm, const Image& partial, const std::vector<int>& order,
                                     const CompositeOptions& options, ImageShare& share, StageTimer& timer) {
  auto mine = exchange(comm, partial, order, options, timer, false, nullptr);
  share = ImageShare{partial.width(), partial.height(), mine.held.rows.begin, mine.holds ? mine.held.rows.count() : 0,
                     std::move(share.pixels)};
  if (!mine.holds) {
    share.pixels.clear();
  } else {
    const std::size_t count = static_cast<std::size_t>(share.rowCount) * static_cast<std::size_t>(partial.width());
    if (mine.buffer >= 0) {  // the blend's own buffer becomes the share; the share's old one is kept for next time
      std::swap(share.pixels, workspace_.blended[mine.buffer]);
      share.pixels.resize(count);
    } else {
      share.pixels.assign(mine.held.pixels, mine.held.pixels + count);
    }
  }
  if (options.inPlace.on()) waitForEveryRank(comm, timer);
}

}  // namespace vl3::compositing
