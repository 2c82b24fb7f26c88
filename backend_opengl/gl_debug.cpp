#include "backend_opengl/gl_debug.hpp"

#include "backend_opengl/gl_error.hpp"
#include "core/backend.hpp"
#include "core/format.hpp"

namespace sph::gl {

namespace {

std::string_view source_name(GLenum s) {
  switch (s) {
    case GL_DEBUG_SOURCE_API: return "api";
    case GL_DEBUG_SOURCE_WINDOW_SYSTEM: return "window system";
    case GL_DEBUG_SOURCE_SHADER_COMPILER: return "shader compiler";
    case GL_DEBUG_SOURCE_THIRD_PARTY: return "third party";
    case GL_DEBUG_SOURCE_APPLICATION: return "application";
    case GL_DEBUG_SOURCE_OTHER: return "other";
  }
  return "unknown source";
}

std::string_view type_name(GLenum t) {
  switch (t) {
    case GL_DEBUG_TYPE_ERROR: return "error";
    case GL_DEBUG_TYPE_DEPRECATED_BEHAVIOR: return "deprecated behaviour";
    case GL_DEBUG_TYPE_UNDEFINED_BEHAVIOR: return "undefined behaviour";
    case GL_DEBUG_TYPE_PORTABILITY: return "portability";
    case GL_DEBUG_TYPE_PERFORMANCE: return "performance";
    case GL_DEBUG_TYPE_MARKER: return "marker";
    case GL_DEBUG_TYPE_PUSH_GROUP: return "push group";
    case GL_DEBUG_TYPE_POP_GROUP: return "pop group";
    case GL_DEBUG_TYPE_OTHER: return "other";
  }
  return "unknown type";
}

std::string_view severity_name(GLenum s) {
  switch (s) {
    case GL_DEBUG_SEVERITY_HIGH: return "high";
    case GL_DEBUG_SEVERITY_MEDIUM: return "medium";
    case GL_DEBUG_SEVERITY_LOW: return "low";
    case GL_DEBUG_SEVERITY_NOTIFICATION: return "notification";
  }
  return "unknown severity";
}

void GLAPIENTRY on_debug_message(GLenum source, GLenum type, GLuint id, GLenum severity, GLsizei length,
                                 const GLchar* message, const void*) {
  if (!forwarded(type, severity)) return;
  const std::string_view text = length >= 0 ? std::string_view(message, static_cast<std::size_t>(length))
                                            : std::string_view(message);
  report_backend_message(format_debug_message(source, type, id, severity, text));
}

}  // namespace

bool forwarded(GLenum type, GLenum severity) {
  if (type == GL_DEBUG_TYPE_ERROR || type == GL_DEBUG_TYPE_UNDEFINED_BEHAVIOR || type == GL_DEBUG_TYPE_DEPRECATED_BEHAVIOR)
    return true;
  // Performance notes say where the driver placed memory, not that a call was wrong (NVIDIA's
  // 580 driver reports every read-back of a GL_DYNAMIC_DRAW storage buffer at medium severity).
  if (type == GL_DEBUG_TYPE_PERFORMANCE) return false;
  return severity == GL_DEBUG_SEVERITY_HIGH || severity == GL_DEBUG_SEVERITY_MEDIUM;
}

std::string format_debug_message(GLenum source, GLenum type, GLuint id, GLenum severity, std::string_view text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == '\0')) text.remove_suffix(1);
  return cat("OpenGL KHR_debug (", type_name(type), ", ", severity_name(severity), " severity, ", source_name(source),
             ", id ", id, "): ", text);
}

void enable_debug_output() {
  glEnable(GL_DEBUG_OUTPUT);
  glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
  glDebugMessageCallback(on_debug_message, nullptr);
  glDebugMessageControl(GL_DONT_CARE, GL_DONT_CARE, GL_DONT_CARE, 0, nullptr, GL_TRUE);
  check("glDebugMessageCallback/glDebugMessageControl (KHR_debug)");
}

}  // namespace sph::gl
