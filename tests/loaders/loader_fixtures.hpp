// Helpers for the loader tests: writing fixture files (bytes, base64, zlib), loading through
// the registry, and comparing two reads of the same data voxel by voxel and as rendered.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "vl3/loader.hpp"

namespace vl3::test {

Volume load(const std::string& path, const LoadOptions& options = {});
std::string loadError(const std::string& path, const LoadOptions& options = {});
void writeFile(const std::string& path, const std::string& bytes);
std::string readWhole(const std::string& path);
std::string base64(const std::string& bytes);
std::string zlibCompress(const std::string& bytes);
// The values of `v` as bytes of `T` in the given byte order.
template <class T>
std::string packed(const std::vector<double>& values, bool bigEndian);
std::vector<double> allValues(const Volume& v);
// Same dims, spacing, origin and values (types may differ).
void expectSameVolume(const Volume& a, const Volume& b, double tolerance = 0.0);
// Both volumes rendered by the reference backend give the same image.
void expectSameRender(const Volume& a, const Volume& b);
// A small analytic field (values 0..250 over dims), the source of the written fixtures.
std::vector<double> fixtureValues(const Index3& dims);

}  // namespace vl3::test
