// What core holds for every compositor: radix-k's default factors, shared by the radix-k
// compositor and the model's radix-k term, and the default share (all rows on rank 0).
#include "vl3/compositor.hpp"

#include <algorithm>

namespace vl3 {

std::vector<int> defaultRadixFactors(int ranks) {
  std::vector<int> primes;
  for (int n = ranks, p = 2; n > 1; ++p)
    while (n % p == 0) {
      primes.push_back(p);
      n /= p;
    }
  std::vector<int> factors;
  for (int p : primes) {
    if (!factors.empty() && factors.back() * p <= 4)
      factors.back() *= p;
    else
      factors.push_back(p);
  }
  std::sort(factors.rbegin(), factors.rend());
  return factors;
}

void Compositor::compositeShare(Communicator& comm, const Image& partial, const std::vector<int>& order,
                                const CompositeOptions& options, ImageShare& share, StageTimer& timer) {
  Image result;
  composite(comm, partial, order, options, result, timer);
  share = ImageShare{partial.width(), partial.height(), 0, 0, {}};
  if (comm.rank() != 0) return;
  share.rowCount = partial.height();
  share.pixels = std::move(result.pixels());
}

}  // namespace vl3
