// Comma lists as the commands' flags take them.
#include "flag_lists.hpp"

#include <sstream>

namespace vl3::app {

std::vector<std::string> splitList(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) items.push_back(item);
  return items;
}

}  // namespace vl3::app
