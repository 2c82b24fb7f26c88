#include "backend_opengl/gl_loader.hpp"

#include <cstdio>
#include <vector>

#include "backend_opengl/gl.hpp"
#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::gl {

namespace {

struct EntryPoint {
  const char* name;
  const void* pointer;
};

// Every GL entry point beyond GL 1.1 that this backend calls (GL 1.1 comes from libOpenGL),
// read after glewInit. Keep it in step with the code: a function missing here is not checked.
std::vector<EntryPoint> entry_points() {
#define SPH_GL_FN(f) EntryPoint{#f, reinterpret_cast<const void*>(f)}
  return {SPH_GL_FN(glGetStringi), SPH_GL_FN(glGetIntegeri_v), SPH_GL_FN(glGetInteger64v),
          SPH_GL_FN(glCreateBuffers), SPH_GL_FN(glNamedBufferStorage), SPH_GL_FN(glClearNamedBufferSubData),
          SPH_GL_FN(glGetNamedBufferSubData), SPH_GL_FN(glCopyNamedBufferSubData), SPH_GL_FN(glBindBufferBase), SPH_GL_FN(glDeleteBuffers),
          SPH_GL_FN(glCreateShader), SPH_GL_FN(glShaderBinary), SPH_GL_FN(glSpecializeShaderARB),
          SPH_GL_FN(glGetShaderiv), SPH_GL_FN(glGetShaderInfoLog), SPH_GL_FN(glDeleteShader),
          SPH_GL_FN(glCreateProgram), SPH_GL_FN(glAttachShader), SPH_GL_FN(glDetachShader),
          SPH_GL_FN(glLinkProgram), SPH_GL_FN(glGetProgramiv), SPH_GL_FN(glGetProgramInfoLog),
          SPH_GL_FN(glDeleteProgram), SPH_GL_FN(glUseProgram), SPH_GL_FN(glDispatchCompute),
          SPH_GL_FN(glMemoryBarrier), SPH_GL_FN(glCreateQueries), SPH_GL_FN(glQueryCounter),
          SPH_GL_FN(glGetQueryiv), SPH_GL_FN(glGetQueryObjectui64v), SPH_GL_FN(glDeleteQueries),
          SPH_GL_FN(glFenceSync), SPH_GL_FN(glClientWaitSync), SPH_GL_FN(glDeleteSync), SPH_GL_FN(glGetSynciv),
          SPH_GL_FN(glDebugMessageCallback), SPH_GL_FN(glDebugMessageControl),
          SPH_GL_FN(glDebugMessageInsert)};
#undef SPH_GL_FN
}

}  // namespace

void load_entry_points() {
  glewExperimental = GL_TRUE;  // load every entry point, not only those of listed extensions
  const GLenum result = glewInit();
  if (result != GLEW_OK && result != GLEW_ERROR_NO_GLX_DISPLAY)
    throw Error(cat("glewInit failed: ", reinterpret_cast<const char*>(glewGetErrorString(result)), " (", result,
                    "); is an OpenGL context current?"));
  // GLEW probes with calls a core profile may reject; those errors are GLEW's, not ours.
  for (int i = 0; i < 16 && glGetError() != GL_NO_ERROR; ++i) {
  }
  std::string missing;
  for (const auto& [name, pointer] : entry_points())
    if (pointer == nullptr) missing += cat(missing.empty() ? "" : ", ", name);
  if (!missing.empty())
    throw Unsupported(cat("glewInit (result ", result, ") left these OpenGL entry points unloaded: ", missing));
}

bool has_extension(std::string_view name) {
  GLint count = 0;
  glGetIntegerv(GL_NUM_EXTENSIONS, &count);
  for (GLint i = 0; i < count; ++i) {
    const auto* ext = reinterpret_cast<const char*>(glGetStringi(GL_EXTENSIONS, static_cast<GLuint>(i)));
    if (ext != nullptr && name == ext) return true;
  }
  return false;
}

int context_version() {
  int major = 0, minor = 0;
  const std::string v = string(GL_VERSION);
  if (std::sscanf(v.c_str(), "%d.%d", &major, &minor) != 2) return 0;
  return major * 10 + minor;
}

std::string string(unsigned name) {
  const auto* s = reinterpret_cast<const char*>(glGetString(static_cast<GLenum>(name)));
  return s != nullptr ? s : "";
}

}  // namespace sph::gl
