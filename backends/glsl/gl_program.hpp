// Shader programs from embedded sources with a #define prelude, compiled once per
// context and prelude; compile and link errors carry the driver's log and the line.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "gl_context.hpp"

namespace vl3::glsl {

struct ShaderSource {
  std::string name;  // for messages: "raycast.frag"
  const char* text;
};

class ProgramCache {
 public:
  explicit ProgramCache(const GlApi& gl) : gl_(gl) {}
  ~ProgramCache();
  ProgramCache(const ProgramCache&) = delete;
  ProgramCache& operator=(const ProgramCache&) = delete;

  // The program of a vertex and a fragment shader, each given as sources joined after
  // "#version 450 core" and the defines; `built` tells whether this call compiled it.
  GLuint program(const std::vector<ShaderSource>& vertex, const std::vector<ShaderSource>& fragment,
                 const std::string& defines, bool& built);

 private:
  GLuint compile(GLenum stage, const std::vector<ShaderSource>& sources, const std::string& defines);
  const GlApi& gl_;
  std::map<std::string, GLuint> programs_;
};

}  // namespace vl3::glsl
