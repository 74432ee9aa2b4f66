// `vl3 render`: flags into a Scene (over a scene file), then the frame loop through the
// single-process or the per-rank driver.
#include "render_command.hpp"

#include <iostream>

#include "commands.hpp"
#include "vl3/error.hpp"
#include "vl3/pipeline/distributed.hpp"
#include "vl3/registry.hpp"

namespace vl3::app {

void RenderCommand::add(CLI::App& app) {
  command_ = app.add_subcommand("render", "render a scene file and/or flags to PNG");
  command_->add_option("scene", sceneFile, "scene file (JSON); flags override it");
  sceneFlags.add(*command_);
  sceneFlags.addComponentSettings(*command_, builtinRegistries().settings);
  command_->add_flag("--quiet", quiet, "do not print the timing table");
  command_->add_flag("--verbose", verbose, "say which kernel variant (the scene's effect set) each backend ran");
  command_->add_flag("--dry-run", dryRun,
                     "print the model's per-stage prediction and per-rank memory for this scene and rank count; "
                     "render nothing");
}

int RenderCommand::run(Communicator* ranks, const std::function<void(int)>& abortAll) {
  Scene scene;
  // A bad value or an unreadable scene or transfer-function file: agreed like a bad flag.
  const auto assemble = [&] {
    if (!sceneFile.empty()) scene = readSceneFile(sceneFile, builtinRegistries().settings);
    sceneFlags.apply(scene);
  };
  if (ranks)
    agreeOnPhase(*ranks, assemble);
  else
    assemble();
  if (dryRun) {
    if (ranks && ranks->rank() != 0) return 0;
    return app::dryRun(scene, ranks ? ranks->size() : 1, std::cout);
  }
  if (scene.out.empty()) scene.out = "vl3.png";
  if (ranks)
    return runAsRank(
        *ranks, [&] { return app::renderDistributed(scene, *ranks, quiet, std::cout, std::cerr, verbose); }, abortAll);
  return app::render(scene, quiet, std::cout, std::cerr, verbose);
}

}  // namespace vl3::app
