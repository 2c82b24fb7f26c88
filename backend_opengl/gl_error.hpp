#pragma once
// GL error checking: every setup call is followed by check_gl naming it, so a failure reads
// "glNamedBufferStorage (position buffer, 320000 bytes) failed: GL_OUT_OF_MEMORY".
#include <string>
#include <string_view>

#include "backend_opengl/gl.hpp"

namespace sph::gl {

std::string_view error_name(GLenum error);

// Drains glGetError: "" when clean, else the errors' names ("GL_INVALID_VALUE, GL_INVALID_ENUM").
std::string take_errors();

// Throws sph::Error (sph::Unsupported for GL_OUT_OF_MEMORY) naming `call` when glGetError reports
// anything; drains every pending error so one failure is not blamed on the next call.
void check(std::string_view call);

}  // namespace sph::gl
