// The flag syntax shared by the CLI and scene files: comma lists, XxYxZ dims, WxH sizes.
// Every part must be consumed whole; errors name the flag and the part that is wrong.
#include "vl3/parse.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "vl3/error.hpp"
#include "vl3/image.hpp"

namespace vl3 {

namespace {

// One value via `parse` (std::stod-like), consumed whole; errors name `what` and the text.
template <class T, class Parse>
T parseWhole(const std::string& part, const std::string& what, const char* kind, Parse parse,
             const std::string& within) {
  try {
    std::size_t used = 0;
    const T value = parse(part, &used);
    if (used != part.size()) throw std::invalid_argument(part);
    return value;
  } catch (const std::exception&) {
    fail(what, "'" + part + "' is not " + kind + (within.empty() ? "" : " (in '" + within + "')"));
  }
}

// "a,b,c" -> values of parseWhole; `count` > 0 fixes how many there must be.
template <class T, class Parse>
std::vector<T> parseList(const std::string& textValue, const std::string& what, std::size_t count, const char* kind,
                         Parse parse) {
  std::vector<T> values;
  std::stringstream in(textValue);
  std::string part;
  while (std::getline(in, part, ',')) values.push_back(parseWhole<T>(part, what, kind, parse, textValue));
  if (count && values.size() != count)
    fail(what, "expected " + std::to_string(count) + " comma-separated values, got '" + textValue + "'");
  if (values.empty()) fail(what, "expected comma-separated values, got '" + textValue + "'");
  return values;
}

double finiteNumber(const std::string& t, std::size_t* used) {
  const double d = std::stod(t, used);
  if (!std::isfinite(d)) throw std::invalid_argument(t);
  return d;
}

}  // namespace

glm::dvec3 parseVec3(const std::string& textValue, const std::string& what) {
  const auto v = parseList<double>(textValue, what, 3, "a number", finiteNumber);
  return {v[0], v[1], v[2]};
}

Index3 parseDims(const std::string& textValue, const std::string& what) {
  const auto v = parseList<std::int64_t>(textValue, what, 3, "an integer",
                                         [](const std::string& t, std::size_t* used) { return std::stoll(t, used); });
  const Index3 dims(v[0], v[1], v[2]);
  checkedVoxelCount(dims, what);
  return dims;
}

void parseImageSize(const std::string& textValue, int& width, int& height, const std::string& what) {
  const auto x = textValue.find('x');
  long long w = 0, h = 0;
  try {
    std::size_t usedW = 0, usedH = 0;
    if (x == std::string::npos) throw std::invalid_argument(textValue);
    w = std::stoll(textValue.substr(0, x), &usedW);
    h = std::stoll(textValue.substr(x + 1), &usedH);
    if (usedW != x || usedH != textValue.size() - x - 1) throw std::invalid_argument(textValue);
  } catch (const std::exception&) {
    fail(what, "expected WIDTHxHEIGHT such as 1024x768, got '" + textValue + "'");
  }
  if (w < 1 || h < 1 || w > kMaxImageSide || h > kMaxImageSide) checkImageSize(0, 0, what + " " + textValue);
  width = static_cast<int>(w);
  height = static_cast<int>(h);
}

std::vector<int> parseIntList(const std::string& textValue, const std::string& what) {
  return parseList<int>(textValue, what, 0, "an integer",
                        [](const std::string& t, std::size_t* used) { return std::stoi(t, used); });
}

double parseNumber(const std::string& textValue, const std::string& what) {
  return parseWhole<double>(textValue, what, "a finite number", finiteNumber, "");
}

std::int64_t parseInteger(const std::string& textValue, const std::string& what) {
  return parseWhole<std::int64_t>(
      textValue, what, "an integer", [](const std::string& t, std::size_t* used) { return std::stoll(t, used); }, "");
}

}  // namespace vl3
