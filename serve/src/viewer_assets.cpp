// The fixed table of the viewer's routes, each an embedded file (cmake/EmbedText.cmake).
#include "vl3/serve/viewer_assets.hpp"

#include <map>

namespace vl3::serve {

namespace assets {
extern const char* const index_html;
extern const char* const viewer_js;
extern const char* const tf_editor_js;
extern const char* const viewer_css;
extern const char* const frames_js;
extern const char* const wall_html;
extern const char* const wall_js;
}  // namespace assets

const char* viewerAsset(const std::string& path) {
  static const std::map<std::string, const char*> kRoutes{
      {"/index.html", assets::index_html}, {"/viewer.js", assets::viewer_js}, {"/tf_editor.js", assets::tf_editor_js},
      {"/viewer.css", assets::viewer_css}, {"/frames.js", assets::frames_js}, {"/wall.html", assets::wall_html},
      {"/wall.js", assets::wall_js}};
  const auto found = kRoutes.find(path);
  return found == kRoutes.end() ? nullptr : found->second;
}

}  // namespace vl3::serve
