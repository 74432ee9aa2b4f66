// What core holds for every compositor: radix-k's default factors, shared by the
// radix-k compositor and the model's radix-k term so both split N the same way.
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

}  // namespace vl3
