// Reading one .vti file as the vti loader does, for loaders whose pieces are .vti files
// (the vthb loader's AMR blocks), and the attribute parsing both use.
#pragma once
#include <array>
#include <cmath>
#include <string>

#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/loader.hpp"

namespace vl3::vti {

// The chosen array of a single-piece ImageData file, placed in world space (cell data at
// cell centres).
Volume loadFile(const std::string& path, const LoadOptions& options);
FileDescription describeFile(const std::string& path, const LoadOptions& options);

// An XML attribute of exactly N finite numbers ("origin", "Spacing", "amr_box"), else
// vl3::Error naming `where` and the attribute.
template <std::size_t N>
std::array<double, N> attributeNumbers(const std::string& where, const std::string& attribute,
                                       const std::string& text) {
  const auto words = splitWords(text);
  if (words.size() != N)
    fail(where, "attribute " + attribute + "=\"" + text + "\" must hold " + std::to_string(N) + " numbers");
  std::array<double, N> values{};
  for (std::size_t i = 0; i < N; ++i) {
    values[i] = parseNumberField(where, "attribute " + attribute, words[i]);
    if (!std::isfinite(values[i])) fail(where, "attribute " + attribute + " holds a non-finite number");
  }
  return values;
}

}  // namespace vl3::vti
