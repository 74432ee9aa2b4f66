// Names of enum values in files, flags and records: one table per enum serves both
// directions, so the name a value prints and the name it parses from cannot drift apart.
#pragma once
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vl3 {

template <class E>
struct NamedValue {
  E value;
  const char* name;
};

template <class E, std::size_t N>
constexpr const char* nameOf(const NamedValue<E> (&table)[N], E value) {
  for (const auto& entry : table)
    if (entry.value == value) return entry.name;
  return table[0].name;  // only for a value the table leaves out
}

template <class E, std::size_t N>
std::optional<E> valueNamed(const NamedValue<E> (&table)[N], std::string_view name) {
  for (const auto& entry : table)
    if (name == entry.name) return entry.value;
  return std::nullopt;
}

// "a, b, c": names as a message lists them.
inline std::string joinedNames(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& name : names) list += (list.empty() ? "" : ", ") + name;
  return list;
}

// "a, b or c", each name between `quote`s: the choices an error message lists.
template <class E, std::size_t N>
std::string namesListed(const NamedValue<E> (&table)[N], const std::string& quote = "") {
  std::string list;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) list += i + 1 == N ? " or " : ", ";
    list += quote;
    list += table[i].name;
    list += quote;
  }
  return list;
}

}  // namespace vl3
