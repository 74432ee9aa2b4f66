// medianOf, which every reported median goes through: the middle value, or for an even
// count the mean of the two middle ones (a quick validation has two rounds).
#include "vl3/timing.hpp"

#include <gtest/gtest.h>

namespace vl3 {
namespace {

TEST(Timing, MedianOfOddEvenAndEmptyLists) {
  EXPECT_EQ(medianOf({}), 0.0);
  EXPECT_EQ(medianOf({4.0}), 4.0);
  EXPECT_EQ(medianOf({9.0, 1.0, 5.0}), 5.0);
  // Two rounds: the mean, not the larger one.
  EXPECT_EQ(medianOf({0.0094, 0.1137}), 0.5 * (0.0094 + 0.1137));
  EXPECT_EQ(medianOf({6.0, 1.0, 3.0, 100.0, 2.0, 5.0}), 4.0);
  EXPECT_EQ(medianOf({2.0, 2.0, 7.0, 2.0}), 2.0);
}

}  // namespace
}  // namespace vl3
