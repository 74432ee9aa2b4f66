// The k-way exchange's schedule, planned alike on every rank from the all-gathered active
// rectangles, so that empty pieces are neither sent nor awaited.
#include "vl3/exchange_plan.hpp"

#include <algorithm>

#include "vl3/compositor.hpp"

namespace vl3 {

Rows splitRows(const Rows& rows, int pieces, int index) {
  const long total = rows.count();
  return {rows.begin + static_cast<int>(total * index / pieces),
          rows.begin + static_cast<int>(total * (index + 1) / pieces)};
}

PixelRect rowsRect(const Rows& rows, int width) { return {0, rows.begin, width, rows.end}; }

int gatherPieces(const Rows& rows) { return std::clamp(rows.count() / 8, 1, 4); }

ExchangeGroup exchangeGroupOf(const std::vector<int>& factors, int round, int position) {
  int stride = 1;
  for (int r = 0; r < round; ++r) stride *= factors[static_cast<std::size_t>(r)];
  const int k = factors[static_cast<std::size_t>(round)];
  const int base = position / (stride * k) * (stride * k) + position % stride;
  ExchangeGroup group;
  group.member = (position - base) / stride;
  for (int i = 0; i < k; ++i) group.positions.push_back(base + i * stride);
  return group;
}

Fold planFold(const std::vector<int>& order) {
  const std::size_t pairs = order.size() - static_cast<std::size_t>(largestPowerOfTwo(static_cast<int>(order.size())));
  Fold fold;
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (i < 2 * pairs && i % 2 == 1) continue;
    if (i < 2 * pairs) fold.pairs.push_back({order[i], order[i + 1]});
    fold.remaining.push_back(order[i]);
  }
  return fold;
}

ExchangePlan planExchange(const std::vector<int>& factors, const std::vector<PixelRect>& start, int width, int height) {
  const std::size_t n = start.size();
  ExchangePlan plan{{std::vector<Rows>(n, Rows{0, height})}, {start}};
  for (std::size_t r = 0; r < factors.size(); ++r) {
    std::vector<Rows> rows(n);
    std::vector<PixelRect> rects(n);
    for (std::size_t p = 0; p < n; ++p) {
      const ExchangeGroup group = exchangeGroupOf(factors, static_cast<int>(r), static_cast<int>(p));
      rows[p] = splitRows(plan.rows[r][p], factors[r], group.member);
      for (int q : group.positions)
        rects[p] = unite(rects[p], intersect(plan.rects[r][static_cast<std::size_t>(q)], rowsRect(rows[p], width)));
    }
    plan.rows.push_back(std::move(rows));
    plan.rects.push_back(std::move(rects));
  }
  return plan;
}

double pixelsReceived(const ExchangePlan& plan, const std::vector<int>& factors, int round, int position, int width,
                      const std::function<bool(int position)>& sends) {
  const auto r = static_cast<std::size_t>(round);
  const ExchangeGroup group = exchangeGroupOf(factors, round, position);
  const PixelRect kept = rowsRect(plan.rows[r + 1][static_cast<std::size_t>(position)], width);
  double pixels = 0;
  for (int q : group.positions)
    if (q != position && (!sends || sends(q)))
      pixels += static_cast<double>(pixelsIn(intersect(plan.rects[r][static_cast<std::size_t>(q)], kept)));
  return pixels;
}

}  // namespace vl3
