// Radix-k's own surface: explicit factors (--radix-k) give the single-rank image whatever their
// order, and factors whose product is not the rank count are refused.
#include <gtest/gtest.h>

#include "compositing_fixtures.hpp"

namespace vl3 {
namespace {

TEST(RadixK, ExplicitFactorsAndTheirErrors) {
  const Camera camera = orbitCamera(test::compositingVolume().geometry(), 120, -25, 1.0);
  const Image whole = test::singleRankRender(camera);
  const test::Partials partials = test::renderPartials(8, camera);
  for (const std::vector<int>& factors : {std::vector<int>{4, 2}, {2, 4}, {2, 2, 2}, {8}}) {
    CompositeOptions options;
    options.radixK = factors;
    EXPECT_LE(test::compareImages(whole, test::compositeInProcess("radix-k", partials, options).image).maxAbsFloat,
              1e-5);
  }
  CompositeOptions wrong;
  wrong.radixK = {3, 2};
  EXPECT_THROW(test::compositeInProcess("radix-k", partials, wrong), Error);
}

}  // namespace
}  // namespace vl3
