// The conformance budgets each backend's README states: exact interpolation, and filtered where
// a backend offers it (a wider one declared from the backend's folder, with its reason there).
#pragma once
#include <string>

#include "declared_budgets.hpp"
#include "test_support.hpp"

namespace vl3::test {

inline Budget exactBudget() { return {2.0, 0.999, 50.0}; }

// Filtered sampling's budget is the device's: texture units (and llvmpipe, for 8-bit textures)
// interpolate in 8-bit fixed point.
inline Budget filteredBudget(const std::string& backend) {
  for (const auto& declared : kDeclaredBudgets)
    if (declared.backend == backend && declared.interpolation == "filtered") return declared.budget;
  return {6.0, 0.99, 40.0};
}

}  // namespace vl3::test
