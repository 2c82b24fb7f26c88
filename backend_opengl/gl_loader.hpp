#pragma once
// Loads the GL entry points for the current context through GLEW and reports what it offers.
#include <string>
#include <string_view>

namespace sph::gl {

// Runs glewInit on the current context and checks that every function this backend calls is
// there. Debian's GLEW is built for GLX, so on an EGL context glewInit returns
// GLEW_ERROR_NO_GLX_DISPLAY after having loaded the GL entry points; that counts as success once
// the functions are non-null. Throws sph::Error naming glewInit or the missing functions.
void load_entry_points();

// Whether the current context lists `name` (glGetStringi(GL_EXTENSIONS, i)).
bool has_extension(std::string_view name);

// GL_VERSION's leading "major.minor" as major * 10 + minor (45, 46), 0 when unreadable.
int context_version();

// A GL string of the current context, "" when the driver returns none.
std::string string(unsigned name);

}  // namespace sph::gl
