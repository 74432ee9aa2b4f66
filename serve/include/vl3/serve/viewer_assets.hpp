// The viewer's files (serve/viewer/), embedded in the binary at build time: no file system
// access, so no path can reach outside them.
#pragma once
#include <string>

namespace vl3::serve {

// The file served at `path` ("/index.html", "/viewer.js", ...), or null for any other path.
const char* viewerAsset(const std::string& path);

}  // namespace vl3::serve
