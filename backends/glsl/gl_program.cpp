// Compiles shader stages from their parts: source string 0 is the version and defines,
// each part after it restarts line numbers (#line 1 N), so the driver's "N:LINE" names it.
#include "gl_program.hpp"

#include <algorithm>

#include "vl3/error.hpp"

namespace vl3::glsl {
namespace {

// The info log of a shader or program whose `status` (compile, link) is false; "" when
// it is true. (glGetShaderiv/InfoLog or the program pair.)
template <class GetParameter, class GetLog>
std::string failureLog(GLuint object, GLenum status, GetParameter getParameter, GetLog getLog) {
  GLint ok = GL_FALSE;
  getParameter(object, status, &ok);
  if (ok == GL_TRUE) return "";
  GLint length = 0;
  getParameter(object, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  getLog(object, length, nullptr, log.data());
  return log.c_str();
}

}  // namespace

ProgramCache::~ProgramCache() {
  for (const auto& [key, program] : programs_) gl_.DeleteProgram(program);
}

GLuint ProgramCache::compile(GLenum stage, const std::vector<ShaderSource>& sources, const std::string& defines) {
  std::vector<std::string> parts{"#version 450 core\n#define VL3_GLSL 1\n" + defines};
  std::string legend = "source 0: the #define prelude";
  for (std::size_t i = 0; i < sources.size(); ++i) {
    parts.push_back("#line 1 " + std::to_string(i + 1) + "\n" + sources[i].text);
    legend += ", " + std::to_string(i + 1) + ": " + sources[i].name;
  }
  std::vector<const char*> pointers;
  for (const auto& part : parts) pointers.push_back(part.c_str());
  const GLuint shader = gl_.CreateShader(stage);
  gl_.ShaderSource(shader, static_cast<GLsizei>(pointers.size()), pointers.data(), nullptr);
  gl_.CompileShader(shader);
  if (const auto log = failureLog(shader, GL_COMPILE_STATUS, gl_.GetShaderiv, gl_.GetShaderInfoLog); !log.empty()) {
    gl_.DeleteShader(shader);
    fail("glsl", "compiling " + sources.back().name + " failed with defines '" + defines + "' (" + legend +
                     "); driver log:\n" + log);
  }
  return shader;
}

GLuint ProgramCache::program(const std::vector<ShaderSource>& vertex, const std::vector<ShaderSource>& fragment,
                             const std::string& defines, bool& built) {
  const std::string key = vertex.back().name + "+" + fragment.back().name + "|" + defines;
  built = false;
  if (const auto found = programs_.find(key); found != programs_.end()) return found->second;
  const GLuint vertexShader = compile(GL_VERTEX_SHADER, vertex, defines);
  GLuint fragmentShader = 0;
  try {
    fragmentShader = compile(GL_FRAGMENT_SHADER, fragment, defines);
  } catch (...) {
    gl_.DeleteShader(vertexShader);
    throw;
  }
  const GLuint program = gl_.CreateProgram();
  gl_.AttachShader(program, vertexShader);
  gl_.AttachShader(program, fragmentShader);
  gl_.LinkProgram(program);
  gl_.DeleteShader(vertexShader);
  gl_.DeleteShader(fragmentShader);
  if (const auto log = failureLog(program, GL_LINK_STATUS, gl_.GetProgramiv, gl_.GetProgramInfoLog); !log.empty()) {
    gl_.DeleteProgram(program);
    fail("glsl", "linking " + key + " failed; driver log:\n" + log);
  }
  built = true;
  programs_.emplace(key, program);
  return program;
}

}  // namespace vl3::glsl
