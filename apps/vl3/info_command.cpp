// `vl3 info`: its flags, then the description commands.cpp prints.
#include "info_command.hpp"

#include <iostream>

#include "commands.hpp"

namespace vl3::app {

void InfoCommand::add(CLI::App& app) {
  command_ = app.add_subcommand("info", "print the loader, arrays, dims, type, spacing, origin, range and a histogram");
  command_->add_option("file", path, "volume file or synthetic:NAME:SIZE")->required();
  loader.add(*command_);
  command_->add_option("--bins", bins, "histogram bins")->check(CLI::Range(1, 4096));
}

int InfoCommand::run() {
  LoadOptions options;
  loader.apply(options);
  return info(path, options, bins, std::cout);
}

}  // namespace vl3::app
