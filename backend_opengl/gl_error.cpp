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

std::string take_errors() {
  std::string all;
  GLenum last = GL_NO_ERROR;
  // A lost context keeps reporting GL_CONTEXT_LOST: bound the drain.
  for (int i = 0; i < 16; ++i) {
    const GLenum e = glGetError();
    if (e == GL_NO_ERROR) break;
    if (e != last) all += cat(all.empty() ? "" : ", ", error_name(e));
    last = e;
  }
  return all;
}

void check(std::string_view call) {
  const std::string errors = take_errors();
  if (errors.empty()) return;
  const std::string message = cat(call, " failed: ", errors);
  if (errors.find("GL_OUT_OF_MEMORY") != std::string::npos)
    throw Unsupported(message + " (the device ran out of memory)");
  throw Error(message);
}

}  // namespace sph::gl
