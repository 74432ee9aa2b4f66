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
// `path` loaded with --array `array` ("" for the first).
Volume loadArray(const std::string& path, const std::string& array = "");
// A header or index file of `input` cut at several points: each an error naming the folder,
// never a crash or a volume; `input` loads again once the file is whole.
void expectTruncationsRefused(const std::string& file, const std::string& input, const std::string& array);
// What the loader chosen for `path` says of it (vl3 info), and whether a note has `words`.
FileDescription describeFile(const std::string& path);
bool notesMention(const FileDescription& description, const std::string& words);
// A writable copy of a shared data folder (or file), to break.
std::string copyOf(const std::string& relative, const std::string& name);
// Replaces the first `from` in the file (which must hold it).
void replaceInFile(const std::string& path, const std::string& from, const std::string& to);
// A copy of `source` named `name` with every `from` replaced by `to` (which must be found).
std::string edited(const std::string& source, const std::string& name, const std::string& from, const std::string& to);
// Loading `path` fails with an error naming the file and every one of `words`.
void expectLoadErrorMentions(const std::string& path, const std::vector<std::string>& words,
                             const LoadOptions& options = {});
// A small analytic field (values 0..250 over dims), the source of the written fixtures.
std::vector<double> fixtureValues(const Index3& dims);

}  // namespace vl3::test
