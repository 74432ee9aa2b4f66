// Settings a component declares for itself (the device a device backend takes, a GL context
// provider): the CLI adds their flags and the scene parser their keys from the declarations, so
// a component brings its settings from its own folder. One left out of the build still declares
// them, so a scene naming them parses and the error says which component is missing.
#pragma once
#include <map>
#include <string>
#include <vector>

namespace vl3 {

struct SettingSpec {
  std::string owner;  // the component that declares it ("opencl")
  std::string key;    // its scene-file key and its key in ComponentSettings ("cl_device")
  std::string flag;   // its flag ("--cl-device")
  std::string help;
};
using SettingSpecs = std::vector<SettingSpec>;

// The settings a component is made with, by key, as given (an absent key: its default).
class ComponentSettings {
 public:
  void set(const std::string& key, const std::string& value) { values_[key] = value; }
  std::string get(const std::string& key, const std::string& fallback = "") const {
    const auto found = values_.find(key);
    return found == values_.end() ? fallback : found->second;
  }

 private:
  std::map<std::string, std::string> values_;
};

}  // namespace vl3
