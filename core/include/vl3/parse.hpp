// Parsers for the flag syntax (also used inside scene files), throwing vl3::Error naming
// `what`: the flag or key being read.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "vl3/volume.hpp"

namespace vl3 {

// Parsers for the flag syntax, throwing vl3::Error naming `what`.
glm::dvec3 parseVec3(const std::string& text, const std::string& what);
Index3 parseDims(const std::string& text, const std::string& what);
void parseImageSize(const std::string& text, int& width, int& height, const std::string& what);
std::vector<int> parseIntList(const std::string& text, const std::string& what);
// One finite number, or one integer, consumed whole ("1.5x" and "nan" are errors).
double parseNumber(const std::string& text, const std::string& what);
std::int64_t parseInteger(const std::string& text, const std::string& what);

}  // namespace vl3
