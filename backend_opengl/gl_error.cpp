#include "backend_opengl/gl_error.hpp"

#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::gl {

std::string_view error_name(GLenum error) {
  switch (error) {
    case GL_NO_ERROR: return "GL_NO_ERROR";
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    case GL_STACK_UNDERFLOW: return "GL_STACK_UNDERFLOW";
    case GL_STACK_OVERFLOW: return "GL_STACK_OVERFLOW";
    case GL_CONTEXT_LOST: return "GL_CONTEXT_LOST";
  }
  return "unknown GL error";
}

void check(std::string_view call) {
  GLenum first = glGetError();
  if (first == GL_NO_ERROR) return;
  std::string all(error_name(first));
  // A lost context keeps reporting GL_CONTEXT_LOST; bound the drain.
  for (int i = 0; i < 16; ++i) {
    const GLenum next = glGetError();
    if (next == GL_NO_ERROR || next == first) break;
    all += cat(", ", error_name(next));
  }
  const std::string message = cat(call, " failed: ", all);
  if (first == GL_OUT_OF_MEMORY) throw Unsupported(message + " (the device ran out of memory)");
  throw Error(message);
}

}  // namespace sph::gl
