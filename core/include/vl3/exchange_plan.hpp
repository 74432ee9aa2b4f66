// Which rows and active rectangle every rank holds before and after each round of a k-way
// exchange: the compositors' schedule and the model's count of the bytes it moves.
#pragma once
#include <functional>
#include <vector>

#include "vl3/image.hpp"

namespace vl3 {

struct Rows {
  int begin = 0;
  int end = 0;  // exclusive
  int count() const { return end - begin; }
  bool operator==(const Rows&) const = default;
};

// Piece `index` of `rows` split into `pieces` near-equal parts (some may be empty).
Rows splitRows(const Rows& rows, int pieces, int index);
// The rows as a rectangle of a `width`-wide frame.
PixelRect rowsRect(const Rows& rows, int width);

// Round `round`'s group of `position` (an index into the visibility order of the exchanging
// ranks), for rounds of `factors`: its members' positions and this one's index among them.
// Groups are taken so that every member's composite covers a contiguous run of the order.
struct ExchangeGroup {
  std::vector<int> positions;
  int member = 0;
};
ExchangeGroup exchangeGroupOf(const std::vector<int>& factors, int round, int position);

// The fold to the largest power of two P of N ranks given front to back: the first N - P
// neighbour pairs each fold their back into their front; `remaining` are the P ranks left, in order.
struct FoldPair {
  int front = 0, back = 0;
};
struct Fold {
  std::vector<FoldPair> pairs;
  std::vector<int> remaining;
};
Fold planFold(const std::vector<int>& order);

// Every position's rows and active rectangle before each round, and last after them all
// (factors.size() + 1 entries), from each position's partial's active rectangle.
struct ExchangePlan {
  std::vector<std::vector<Rows>> rows;
  std::vector<std::vector<PixelRect>> rects;
};
ExchangePlan planExchange(const std::vector<int>& factors, const std::vector<PixelRect>& start, int width, int height);

// How many pieces a strip of `rows` travels to rank 0 in: up to four, of at least 8 rows, so
// that the root receives and places the first while the sender still blends the rest.
int gatherPieces(const Rows& rows);

// Pixels position `position` receives in round `round` of `plan`: every other group member's
// active part of the rows it keeps; with `sends`, only from the members it says send theirs
// (the others' are read in place).
double pixelsReceived(const ExchangePlan& plan, const std::vector<int>& factors, int round, int position, int width,
                      const std::function<bool(int position)>& sends = {});

}  // namespace vl3
