// Procedural volumes that need no files: the Marschner-Lobb test signal and a
// smooth multi-scale field like the paper's strong-scaling data set, at any size.
#pragma once
#include <string>

#include "vl3/sparse_field.hpp"
#include "vl3/volume.hpp"

namespace vl3 {

// Marschner-Lobb signal on [-1, 1]^3 (f_M = 6, alpha = 0.25), values in [0, 1].
double marschnerLobb(double x, double y, double z);
// Deterministic smooth field on [0, 1]^3 with values in [0, 1].
double syntheticField(double x, double y, double z);

// Samples `name` ("marschner-lobb" or "field") on a grid of dims, scaled to the
// type's range for integer types (values in [0, 1] for floats).
Volume makeSyntheticVolume(const std::string& name, const Index3& dims, VoxelType type);
// Voxels [lo, hi] (inclusive) of the same volume, each equal to the whole volume's.
Volume makeSyntheticRegion(const std::string& name, const Index3& dims, VoxelType type, const Index3& lo,
                           const Index3& hi);

// A sparse volume with 5% of its voxels active on `geometry`: twelve blobs of the smooth field
// (radius a tenth of the x size) in background 0, built page by page, never dense; only
// `window` of the lattice (an MPI rank's, or wholeLattice(geometry)).
SparseField makeSparseBlobs(const Geometry& geometry, const LatticeWindow& window);

}  // namespace vl3
