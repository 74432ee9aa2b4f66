// `vl3 info`: its flags, then the description commands.cpp prints.
#include "info_command.hpp"

#include <iostream>

#include "commands.hpp"

namespace vl3::app {

void InfoCommand::add(CLI::App& app) {
  command_ = app.add_subcommand("info", "print the loader, arrays, dims, type, spacing, origin, range and a histogram");
  command_->add_option("file", path, "volume file or synthetic:NAME:SIZE")->required();
  loaderFlags.add(*command_, [](const SceneSetting& setting) { return setting.group() == "loader"; });
  command_->add_option("--bins", bins, "histogram bins")->check(CLI::Range(1, 4096));
}

int InfoCommand::run() {
  Scene scene;
  loaderFlags.apply(scene);
  return info(path, scene.load, bins, std::cout);
}

}  // namespace vl3::app
