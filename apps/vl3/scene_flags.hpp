// The flags of the scene settings (pipeline/scene_settings.hpp) and of the components, added to a
// command and applied over a Scene: `vl3 render` takes them all, `vl3 info` the loader group.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "vl3/component_settings.hpp"
#include "vl3/pipeline/scene_settings.hpp"

namespace vl3::app {

class SceneFlags {
 public:
  // Adds the flag of every setting `wanted` picks (every setting with a flag when empty).
  void add(CLI::App& command, const std::function<bool(const SceneSetting&)>& wanted = {});
  // Adds the flags the components declare for themselves (Registries::settings), compiled in or
  // not; given, they go into Scene::device.
  void addComponentSettings(CLI::App& command, const SettingSpecs& settings);
  // Into `scene`, each flag given, in the table's order; a bad value throws vl3::Error naming the flag.
  void apply(Scene& scene) const;

 private:
  struct Given {
    const SceneSetting* setting;
    CLI::Option* option;
  };
  std::vector<Given> flags_;
  std::map<std::string, std::string> values_;  // by scene key; std::map keeps each value's address
  std::map<std::string, bool> switches_;
  std::vector<std::pair<std::string, CLI::Option*>> componentFlags_;  // by scene key
  std::map<std::string, std::string> componentValues_;
};

}  // namespace vl3::app
