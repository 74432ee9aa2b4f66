// The scene's settings, each declared once: file key, render flag, help, and how it is read and
// written. The scene parser, the CLI and the ranks' scene comparison all read this one table.
#pragma once
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "vl3/pipeline/scene.hpp"

namespace vl3 {

// Where a scene file's values come from: errors name `source`; relative paths resolve
// against `baseDir`.
struct SceneFile {
  std::string source;
  std::string baseDir;
};

struct SceneSetting {
  std::string key;        // the scene file's key; "camera.fov" is "fov" in the file's "camera" object
  std::string flag;       // the flag and its aliases as CLI11 spells them ("--array,--grid"); "" = file only
  std::string help;       // the flag's help
  std::string metavar;    // its value as the help shows it ("NUMBER", "X,Y,Z")
  bool isSwitch = false;  // the flag takes no value: given, it turns the setting on
  std::function<void(Scene&, const nlohmann::json&, const SceneFile&)> read;
  std::function<void(Scene&, const std::string& text, const std::string& flag)> parse;  // the flag's value
  std::function<nlohmann::json(const Scene&)> write;  // in the file's syntax; null: unset, left out

  std::string group() const;     // the object it lives in ("camera", "loader"), or "" at the top
  std::string name() const;      // its key inside that object
  std::string flagName() const;  // the flag's first name, which errors use ("--array")
};

// Every scene setting but the components' own (Registries::settings), in the CLI's order.
const std::vector<SceneSetting>& sceneSettings();

}  // namespace vl3
