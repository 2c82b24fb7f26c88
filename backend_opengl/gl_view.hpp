#pragma once
// `sph view` on OpenGL: the backend in a GLFW window's context (window/), drawing into an
// offscreen target blitted to the window. The factory's open_view (opengl_backend.cpp).
#include <memory>

#include "core/backend.hpp"

namespace sph::gl {

std::unique_ptr<LiveView> open_view(const BackendOptions& options, const ViewSettings& settings);

}  // namespace sph::gl
