// Radix-k exchange and the power-of-two fold. Groups are taken so that every
// member's current composite covers a contiguous run of the visibility order.
#include "radix_exchange.hpp"

#include <algorithm>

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

RegionResult radixExchange(Communicator& comm, const Image& own, const std::vector<int>& active,
                           const std::vector<int>& factors, const CompositeOptions& options, StageTimer& timer) {
  const bool compress = options.compress;
  const int width = own.width();
  RegionResult result;
  const int position = indexOf(active, comm.rank());
  if (position < 0) return result;
  long product = 1;
  for (int k : factors) product *= k;
  if (product != static_cast<long>(active.size()))
    throw Error("compositing: radix-k factors multiply to " + std::to_string(product) + ", not the " +
                std::to_string(active.size()) + " compositing ranks");
  result.holds = true;
  result.rows = {0, own.height()};
  // The rows held so far: the partial image itself until the first round has blended.
  const Rgba* held = own.pixels().data();
  int stride = 1;
  for (std::size_t round = 0; round < factors.size(); ++round) {
    const int k = factors[round];
    const int base = position / (stride * k) * (stride * k) + position % stride;
    const int member = (position - base) / stride;
    std::vector<int> members;
    for (int i = 0; i < k; ++i) members.push_back(active[static_cast<std::size_t>(base + i * stride)]);
    const int tag = kRoundTag + static_cast<int>(round);
    const Rows mineRows = splitRows(result.rows, k, member);
    auto rowsIn = [&](const Rows& piece) { return held + static_cast<long>(piece.begin - result.rows.begin) * width; };
    const std::size_t count = static_cast<std::size_t>(mineRows.count()) * static_cast<std::size_t>(width);
    std::vector<std::vector<Rgba>> received(static_cast<std::size_t>(k));
    std::vector<PixelSpan> pieces(static_cast<std::size_t>(k));
    {
      auto network = timer.measure(stage::network);
      for (int i = 0; i < k; ++i) {
        if (i == member) continue;
        const Rows piece = splitRows(result.rows, k, i);
        comm.send(members[static_cast<std::size_t>(i)], tag, encodeRows(rowsIn(piece), width, piece, compress));
      }
      for (int i = 0; i < k; ++i) {
        if (i == member) continue;
        Rows rows;
        auto& pixels = received[static_cast<std::size_t>(i)];
        pixels = decodeRows(comm.receive(members[static_cast<std::size_t>(i)], tag), width, rows);
        if (rows.begin != mineRows.begin || rows.end != mineRows.end)
          throw Error("compositing: a rank sent rows for the wrong region");
        pieces[static_cast<std::size_t>(i)] = spanOf(pixels);
      }
      comm.flush();
    }
    pieces[static_cast<std::size_t>(member)] = {rowsIn(mineRows), count};
    std::vector<Rgba> blended(count);
    blendInOrder(pieces, width, blended.data(), options, timer);
    result.pixels = std::move(blended);
    held = result.pixels.data();
    result.rows = mineRows;
    stride *= k;
  }
  if (factors.empty()) result.pixels = own.pixels();
  return result;
}

void StripCompositor::composite(Communicator& comm, const Image& partial, const std::vector<int>& order,
                                const CompositeOptions& options, Image& result, StageTimer& timer) {
  const auto mine = exchange(comm, partial, order, options, timer);
  gatherToRoot(comm, mine.pixels, mine.rows, partial.width(), partial.height(), mine.holds, options.compress, result,
               timer);
}

void StripCompositor::compositeShare(Communicator& comm, const Image& partial, const std::vector<int>& order,
                                     const CompositeOptions& options, ImageShare& share, StageTimer& timer) {
  auto mine = exchange(comm, partial, order, options, timer);
  share = ImageShare{partial.width(), partial.height(), mine.rows.begin, mine.holds ? mine.rows.count() : 0, {}};
  if (mine.holds) share.pixels = std::move(mine.pixels);
}

std::vector<int> foldToPowerOfTwo(Communicator& comm, const Image& partial, Image& folded,
                                  const std::vector<int>& order, const CompositeOptions& options, StageTimer& timer) {
  const bool compress = options.compress;
  const int n = static_cast<int>(order.size());
  int power = 1;
  while (power * 2 <= n) power *= 2;
  const int extra = n - power;
  std::vector<int> remaining;
  for (int i = 0; i < n; ++i) {
    const bool pairFront = i < 2 * extra && i % 2 == 0, pairBack = i < 2 * extra && i % 2 == 1;
    if (!pairBack) remaining.push_back(order[static_cast<std::size_t>(i)]);
    if (order[static_cast<std::size_t>(i)] != comm.rank()) continue;
    if (pairBack) {
      auto network = timer.measure(stage::network);
      comm.send(order[static_cast<std::size_t>(i - 1)], kFoldTag,
                encodeRows(partial.pixels().data(), partial.width(), {0, partial.height()}, compress));
      comm.flush();
    } else if (pairFront) {
      Rows rows;
      std::vector<Rgba> back;
      {
        auto network = timer.measure(stage::network);
        back = decodeRows(comm.receive(order[static_cast<std::size_t>(i + 1)], kFoldTag), partial.width(), rows);
      }
      if (back.size() != partial.pixelCount()) throw Error("compositing: a folded image of the wrong size");
      folded = Image(partial.width(), partial.height());
      blendInOrder({spanOf(partial.pixels()), spanOf(back)}, partial.width(), folded.pixels().data(), options, timer);
    }
  }
  return remaining;
}

}  // namespace vl3::compositing
