// The scene settings' flags: one CLI11 option per table row, read back as text and parsed by
// the row itself, so a flag and its scene key take the same values and give the same errors.
#include "scene_flags.hpp"

namespace vl3::app {

void SceneFlags::add(CLI::App& command, const std::function<bool(const SceneSetting&)>& wanted) {
  for (const auto& setting : sceneSettings()) {
    if (setting.flag.empty() || (wanted && !wanted(setting))) continue;
    CLI::Option* option =
        setting.isSwitch
            ? command.add_flag(setting.flag, switches_[setting.key], setting.help)
            : command.add_option(setting.flag, values_[setting.key], setting.help)->type_name(setting.metavar);
    flags_.push_back({&setting, option});
  }
}

void SceneFlags::apply(Scene& scene) const {
  for (const auto& [setting, option] : flags_)
    if (option->count() > 0)
      setting->parse(scene, setting->isSwitch ? "" : values_.at(setting->key), setting->flagName());
}

}  // namespace vl3::app
