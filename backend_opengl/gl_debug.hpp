#pragma once
// KHR_debug: every error, undefined- or deprecated-behaviour message, and the driver's other
// messages of high and medium severity except performance notes, go to
// sph::report_backend_message (the tests fail on any). Synchronous, so a message arrives
// inside the call that caused it.
#include <string>
#include <string_view>

#include "backend_opengl/gl.hpp"

namespace sph::gl {

// Installs the callback on the current context (call after load_entry_points).
void enable_debug_output();

// Whether a message of this type and severity is forwarded.
bool forwarded(GLenum type, GLenum severity);

std::string format_debug_message(GLenum source, GLenum type, GLuint id, GLenum severity, std::string_view text);

}  // namespace sph::gl
