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

void SceneFlags::addComponentSettings(CLI::App& command, const SettingSpecs& settings) {
  for (const auto& setting : settings)
    componentFlags_.emplace_back(setting.key, command.add_option(setting.flag, componentValues_[setting.key],
                                                                 setting.help + " [" + setting.owner + "]"));
}

void SceneFlags::apply(Scene& scene) const {
  for (const auto& [setting, option] : flags_)
    if (option->count() > 0)
      setting->parse(scene, setting->isSwitch ? "" : values_.at(setting->key), setting->flagName());
  for (const auto& [key, option] : componentFlags_)
    if (option->count() > 0) scene.device.set(key, componentValues_.at(key));
}

}  // namespace vl3::app
