// Typed reads of scene-file JSON fields, each failing with a message that names the key:
// shared by the scene and effects parsers (core-internal).
#pragma once
#include <cmath>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "vl3/error.hpp"
#include "vl3/names.hpp"

namespace vl3::json_fields {

using nlohmann::json;

// Fails naming the first key of `object` not in `allowed` (`context` is its dotted path).
inline void checkKeys(const json& object, const std::set<std::string>& allowed, const std::string& source,
                      const std::string& context) {
  if (!object.is_object()) fail(source, "'" + context + "' must be an object");
  for (const auto& [key, value] : object.items()) {
    if (allowed.count(key)) continue;
    std::string list;
    for (const auto& name : allowed) list += (list.empty() ? "" : ", ") + name;
    fail(source, "unknown key '" + (context.empty() ? key : context + "." + key) + "' (expected one of: " + list + ")");
  }
}

inline double number(const json& value, const std::string& source, const std::string& key) {
  if (!value.is_number() || !std::isfinite(value.get<double>())) fail(source, "'" + key + "' must be a finite number");
  return value.get<double>();
}

inline int integer(const json& value, const std::string& source, const std::string& key) {
  if (!value.is_number_integer()) fail(source, "'" + key + "' must be an integer");
  return value.get<int>();
}

inline std::string text(const json& value, const std::string& source, const std::string& key) {
  if (!value.is_string()) fail(source, "'" + key + "' must be a string");
  return value.get<std::string>();
}

inline glm::dvec3 vec3(const json& value, const std::string& source, const std::string& key) {
  if (!value.is_array() || value.size() != 3) fail(source, "'" + key + "' must be an array of 3 numbers");
  return {number(value[0], source, key), number(value[1], source, key), number(value[2], source, key)};
}

inline bool boolean(const json& value, const std::string& source, const std::string& key) {
  if (!value.is_boolean()) fail(source, "'" + key + "' must be true or false");
  return value.get<bool>();
}

// A text field naming one of `table`'s values; fails with the name and the choices.
template <class E, std::size_t N>
E named(const json& value, const NamedValue<E> (&table)[N], const std::string& source, const std::string& key) {
  const std::string name = text(value, source, key);
  if (const auto found = valueNamed(table, name)) return *found;
  fail(source, "'" + key + "' is '" + name + "'; expected " + namesListed(table));
}

}  // namespace vl3::json_fields
