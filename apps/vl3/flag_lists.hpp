// Comma lists as the commands' flags take them (--backends tbb,opencl).
#pragma once
#include <string>
#include <vector>

namespace vl3::app {

// The non-empty items of "a,b,,c".
std::vector<std::string> splitList(const std::string& text);

}  // namespace vl3::app
