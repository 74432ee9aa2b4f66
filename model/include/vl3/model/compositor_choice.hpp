// The model's answer to `--compositor auto`, in the form the per-rank frame loop asks for
// it: the registries and scene must outlive the chooser.
#pragma once
#include "vl3/pipeline/distributed.hpp"

namespace vl3::model {

CompositorChooser compositorChooser(const Registries& registries, const Scene& scene);

}  // namespace vl3::model
