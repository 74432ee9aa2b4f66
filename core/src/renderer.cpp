// Names of the interpolation modes, as flags, scene files and frame records
// spell them.
#include "vl3/renderer.hpp"

#include "vl3/error.hpp"
#include "vl3/names.hpp"

namespace vl3 {

namespace {
constexpr NamedValue<Interpolation> kInterpolationNames[] = {
    {Interpolation::Exact, "exact"}, {Interpolation::Filtered, "filtered"}, {Interpolation::Nearest, "nearest"}};
}  // namespace

const char* interpolationName(Interpolation interpolation) { return nameOf(kInterpolationNames, interpolation); }

Interpolation parseInterpolation(const std::string& text, const std::string& where) {
  if (const auto interpolation = valueNamed(kInterpolationNames, text)) return *interpolation;
  fail(where, "expected " + namesListed(kInterpolationNames, "'") + ", got '" + text + "'");
}

}  // namespace vl3
