// One-slice volumes as slabs: a loader wrapped so that an axis of one point (a single DICOM
// slice, a 2D NRRD or VTK image) is read as two, half a spacing either side of the slice.
#pragma once
#include <memory>

#include "vl3/loader.hpp"

namespace vl3 {

// Every loader selectLoader returns is wrapped so (docs/loaders.md, One-slice volumes).
std::unique_ptr<Loader> readingSlicesAsSlabs(std::unique_ptr<Loader> loader);

}  // namespace vl3
