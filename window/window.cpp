#include "window/window.hpp"
#include "window/vulkan_surface.hpp"

#include <vulkan/vulkan.h>  // before GLFW: glfwCreateWindowSurface is declared with it
#define GLFW_INCLUDE_NONE    // no GL header: the OpenGL backend includes GLEW itself
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::window {

namespace {

std::mutex glfw_mutex;
int glfw_users = 0;
thread_local std::string glfw_last_error;

void glfw_acquire() {
  std::lock_guard lock(glfw_mutex);
  if (glfw_users == 0) {
    glfwSetErrorCallback([](int code, const char* description) {
      glfw_last_error = cat(description ? description : "?", " (GLFW error 0x", std::hex, code, ")");
    });
    if (!glfwInit())
      throw Unsupported(cat("glfwInit failed: ", glfw_last_error.empty() ? "no reason given" : glfw_last_error,
                            "; a window needs a display (run sph view under xvfb-run on a headless machine; "
                            "sph render and the headless backends need none)"));
  }
  ++glfw_users;
}

void glfw_release() {
  std::lock_guard lock(glfw_mutex);
  if (--glfw_users == 0) glfwTerminate();
}

ViewInput& input_of(GLFWwindow* w) { return *static_cast<ViewInput*>(glfwGetWindowUserPointer(w)); }

// Keys: space pause, s single step, r reset, c next colouring field, escape quit; arrows or a
// left-button drag orbit a 3D view, +/- and the wheel zoom.
void install_callbacks(GLFWwindow* window, ViewInput* input) {
  glfwSetWindowUserPointer(window, input);
  glfwSetKeyCallback(window, [](GLFWwindow* w, int key, int, int action, int) {
    ViewInput& in = input_of(w);
    if (action != GLFW_PRESS && action != GLFW_REPEAT) return;
    switch (key) {
      case GLFW_KEY_ESCAPE: glfwSetWindowShouldClose(w, GLFW_TRUE); break;
      case GLFW_KEY_SPACE:
        if (action == GLFW_PRESS) in.paused = !in.paused;
        break;
      case GLFW_KEY_S:
        in.paused = true;  // a single step stops a running simulation first
        ++in.single_steps;
        break;
      case GLFW_KEY_R: in.reset = true; break;
      case GLFW_KEY_C: in.next_field = true; break;
      case GLFW_KEY_LEFT: in.yaw -= 5.0; break;
      case GLFW_KEY_RIGHT: in.yaw += 5.0; break;
      case GLFW_KEY_UP: in.pitch += 5.0; break;
      case GLFW_KEY_DOWN: in.pitch -= 5.0; break;
      case GLFW_KEY_EQUAL:
      case GLFW_KEY_KP_ADD: in.zoom *= 0.9; break;
      case GLFW_KEY_MINUS:
      case GLFW_KEY_KP_SUBTRACT: in.zoom /= 0.9; break;
      default: break;
    }
  });
  glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int button, int action, int) {
    ViewInput& in = input_of(w);
    if (button == GLFW_MOUSE_BUTTON_LEFT) in.dragging = action == GLFW_PRESS;
    glfwGetCursorPos(w, &in.cursor_x, &in.cursor_y);
  });
  glfwSetCursorPosCallback(window, [](GLFWwindow* w, double x, double y) {
    ViewInput& in = input_of(w);
    if (in.dragging) {
      in.yaw -= 0.4 * (x - in.cursor_x);
      in.pitch += 0.4 * (y - in.cursor_y);
    }
    in.cursor_x = x;
    in.cursor_y = y;
  });
  glfwSetScrollCallback(window, [](GLFWwindow* w, double, double dy) { input_of(w).zoom *= std::pow(0.9, dy); });
}

GLFWwindow* create_vulkan_window(const Settings& s) {
  if (!glfwVulkanSupported())
    throw Unsupported("GLFW found no Vulkan loader with window-system support (glfwVulkanSupported)");
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  glfwWindowHint(GLFW_VISIBLE, s.visible ? GLFW_TRUE : GLFW_FALSE);
  glfw_last_error.clear();
  GLFWwindow* w = glfwCreateWindow(s.width, s.height, s.title.c_str(), nullptr, nullptr);
  if (w == nullptr) throw Unsupported(cat("glfwCreateWindow failed: ", glfw_last_error));
  return w;
}

GLFWwindow* create_opengl_window(const Settings& s, std::string& platform) {
  std::string failures;
  for (const int version_minor : {6, 5}) {
    glfwDefaultWindowHints();
    glfwWindowHint(GLFW_CLIENT_API, GLFW_OPENGL_API);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, version_minor);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_DEBUG_CONTEXT, s.debug ? GLFW_TRUE : GLFW_FALSE);
    glfwWindowHint(GLFW_VISIBLE, s.visible ? GLFW_TRUE : GLFW_FALSE);
    glfw_last_error.clear();
    if (GLFWwindow* w = glfwCreateWindow(s.width, s.height, s.title.c_str(), nullptr, nullptr)) {
      platform = cat("GLFW ", glfwGetVersionString(), " window (OpenGL 4.", version_minor, " requested)");
      glfwMakeContextCurrent(w);
      return w;
    }
    failures += cat(failures.empty() ? "" : "; ", "4.", version_minor, ": ", glfw_last_error);
  }
  throw Unsupported(cat("glfwCreateWindow found no OpenGL 4.6 or 4.5 core context (", failures, ")"));
}

}  // namespace

Window::Window(Api api, const Settings& settings) {
  glfw_acquire();
  try {
    window_ = api == Api::vulkan ? create_vulkan_window(settings) : create_opengl_window(settings, platform_);
  } catch (...) {
    glfw_release();
    throw;
  }
  install_callbacks(window_, &input_);
}

Window::~Window() {
  if (glfwGetCurrentContext() == window_) glfwMakeContextCurrent(nullptr);
  glfwDestroyWindow(window_);
  glfw_release();
}

bool Window::should_close() const { return glfwWindowShouldClose(window_) != 0; }
void Window::poll_events() { glfwPollEvents(); }
void Window::wait_events(double seconds) { glfwWaitEventsTimeout(seconds); }

std::pair<std::uint32_t, std::uint32_t> Window::framebuffer_size() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  return {static_cast<std::uint32_t>(std::max(w, 0)), static_cast<std::uint32_t>(std::max(h, 0))};
}

void Window::set_title(const std::string& title) { glfwSetWindowTitle(window_, title.c_str()); }

void Window::make_current() {
  if (glfwGetCurrentContext() != window_) glfwMakeContextCurrent(window_);
}

void Window::swap_buffers() { glfwSwapBuffers(window_); }
void Window::swap_interval(int interval) { glfwSwapInterval(interval); }

std::vector<std::string> vulkan_instance_extensions() {
  std::uint32_t count = 0;
  const char** names = glfwGetRequiredInstanceExtensions(&count);
  if (names == nullptr) throw Unsupported(cat("GLFW names no Vulkan surface extensions: ", glfw_last_error));
  return std::vector<std::string>(names, names + count);
}

VkSurfaceKHR create_vulkan_surface(const Window& window, VkInstance instance) {
  VkSurfaceKHR s = VK_NULL_HANDLE;
  const VkResult r = glfwCreateWindowSurface(instance, window.handle(), nullptr, &s);
  if (r != VK_SUCCESS) throw Unsupported(cat("glfwCreateWindowSurface failed (VkResult ", r, "): ", glfw_last_error));
  return s;
}

}  // namespace sph::window
