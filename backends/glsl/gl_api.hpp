// The OpenGL 4.5 core functions vl3 calls, loaded through the current context
// provider (OSMesa or EGL) into one table, so no GL loader library is needed.
#pragma once
#include <GL/glcorearb.h>

#include <string>

namespace vl3::glsl {

#define VL3_GL_FUNCTIONS(X)                                    \
  X(PFNGLGETSTRINGPROC, GetString)                             \
  X(PFNGLGETINTEGERVPROC, GetIntegerv)                         \
  X(PFNGLGETERRORPROC, GetError)                               \
  X(PFNGLFINISHPROC, Finish)                                   \
  X(PFNGLGENTEXTURESPROC, GenTextures)                         \
  X(PFNGLDELETETEXTURESPROC, DeleteTextures)                   \
  X(PFNGLBINDTEXTUREPROC, BindTexture)                         \
  X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                     \
  X(PFNGLTEXPARAMETERIPROC, TexParameteri)                     \
  X(PFNGLTEXIMAGE1DPROC, TexImage1D)                           \
  X(PFNGLTEXIMAGE2DPROC, TexImage2D)                           \
  X(PFNGLTEXIMAGE3DPROC, TexImage3D)                           \
  X(PFNGLTEXSUBIMAGE2DPROC, TexSubImage2D)                     \
  X(PFNGLPIXELSTOREIPROC, PixelStorei)                         \
  X(PFNGLCREATESHADERPROC, CreateShader)                       \
  X(PFNGLSHADERSOURCEPROC, ShaderSource)                       \
  X(PFNGLCOMPILESHADERPROC, CompileShader)                     \
  X(PFNGLGETSHADERIVPROC, GetShaderiv)                         \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)               \
  X(PFNGLDELETESHADERPROC, DeleteShader)                       \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram)                     \
  X(PFNGLATTACHSHADERPROC, AttachShader)                       \
  X(PFNGLLINKPROGRAMPROC, LinkProgram)                         \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                       \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)             \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                     \
  X(PFNGLUSEPROGRAMPROC, UseProgram)                           \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                 \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)           \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                 \
  X(PFNGLFRAMEBUFFERTEXTURE2DPROC, FramebufferTexture2D)       \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)   \
  X(PFNGLVIEWPORTPROC, Viewport)                               \
  X(PFNGLSCISSORPROC, Scissor)                                 \
  X(PFNGLCLEARCOLORPROC, ClearColor)                           \
  X(PFNGLCLEARPROC, Clear)                                     \
  X(PFNGLENABLEPROC, Enable)                                   \
  X(PFNGLDISABLEPROC, Disable)                                 \
  X(PFNGLBLENDFUNCSEPARATEPROC, BlendFuncSeparate)             \
  X(PFNGLBLENDEQUATIONPROC, BlendEquation)                     \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                 \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)           \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                 \
  X(PFNGLDRAWARRAYSPROC, DrawArrays)                           \
  X(PFNGLREADPIXELSPROC, ReadPixels)                           \
  X(PFNGLGENBUFFERSPROC, GenBuffers)                           \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                     \
  X(PFNGLGETINTEGER64VPROC, GetInteger64v)                     \
  X(PFNGLBINDBUFFERPROC, BindBuffer)                           \
  X(PFNGLBUFFERDATAPROC, BufferData)                           \
  X(PFNGLBINDBUFFERBASEPROC, BindBufferBase)                   \
  X(PFNGLGETBUFFERSUBDATAPROC, GetBufferSubData)               \
  X(PFNGLGENQUERIESPROC, GenQueries)                           \
  X(PFNGLDELETEQUERIESPROC, DeleteQueries)                     \
  X(PFNGLBEGINQUERYPROC, BeginQuery)                           \
  X(PFNGLENDQUERYPROC, EndQuery)                               \
  X(PFNGLGETQUERYOBJECTUI64VPROC, GetQueryObjectui64v)         \
  X(PFNGLMEMORYBARRIERPROC, MemoryBarrier)                     \
  X(PFNGLGETPROGRAMRESOURCEINDEXPROC, GetProgramResourceIndex) \
  X(PFNGLGETPROGRAMRESOURCEIVPROC, GetProgramResourceiv)

struct GlApi {
#define VL3_GL_MEMBER(type, name) type name = nullptr;
  VL3_GL_FUNCTIONS(VL3_GL_MEMBER)
#undef VL3_GL_MEMBER

  // Loads every function through `lookup` ("glName" -> address); throws vl3::Error
  // naming the first one the context does not provide.
  template <class Lookup>
  void load(Lookup lookup, const std::string& provider);
  // Throws vl3::Error naming `what` if GL reports an error (out of memory, ...).
  void check(const std::string& what) const;
};

void failMissing(const std::string& function, const std::string& provider);

template <class Lookup>
void GlApi::load(Lookup lookup, const std::string& provider) {
#define VL3_GL_LOAD(type, name)                      \
  name = reinterpret_cast<type>(lookup("gl" #name)); \
  if (!name) failMissing("gl" #name, provider);
  VL3_GL_FUNCTIONS(VL3_GL_LOAD)
#undef VL3_GL_LOAD
}

}  // namespace vl3::glsl
