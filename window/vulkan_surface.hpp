#pragma once
// What a Vulkan backend needs from a window (window.hpp, made with Api::vulkan) to present into it.
#include <string>
#include <vector>

#include <vulkan/vulkan_core.h>

#include "window/window.hpp"

namespace sph::window {

// The instance extensions a window surface needs here (throws sph::Unsupported when GLFW names
// none). GLFW must be started: call it while a Window exists.
std::vector<std::string> vulkan_instance_extensions();
// The window's surface on `instance` (throws sph::Unsupported); destroy it before the window.
VkSurfaceKHR create_vulkan_surface(const Window& window, VkInstance instance);

}  // namespace sph::window
