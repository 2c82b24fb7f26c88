#pragma once
// The viewer's window, the one part of the program that touches GLFW: the library's start and
// end (counted: every window holds it), a window for Vulkan (no client API: the backend makes its
// surface through vulkan_surface.hpp) or for OpenGL (a core context, 4.6 where the driver gives
// it, else 4.5), and the viewer's keys and mouse (ViewInput). GLFW's and Vulkan's types stay out
// of this header; backends open such windows in their BackendFactory::open_view.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/live_view.hpp"

struct GLFWwindow;

namespace sph::window {

struct Settings {
  int width = 1000, height = 1000;
  std::string title = "sph-bench";
  bool visible = true;
  bool debug = false;  // OpenGL: a debug context (KHR_debug messages in full)
};

enum class Api { vulkan, opengl };

class Window final : public ViewWindow {
 public:
  // Throws sph::Unsupported when GLFW does not start (no display), finds no Vulkan loader with
  // window-system support, or makes no window (for OpenGL: no 4.6 or 4.5 core context). An
  // OpenGL window's context is current after construction.
  Window(Api api, const Settings& settings);
  ~Window() override;

  bool should_close() const override;
  void poll_events() override;
  void wait_events(double seconds) override;
  std::pair<std::uint32_t, std::uint32_t> framebuffer_size() const override;
  void set_title(const std::string& title) override;
  ViewInput& input() override { return input_; }

  GLFWwindow* handle() const { return window_; }

  // OpenGL windows: how the context was made ("GLFW 3.3.8 X11 ... window (OpenGL 4.6
  // requested)"), the context made current on this thread, buffers swapped, the swap interval
  // (0: no wait for vertical sync) of the current context.
  const std::string& platform() const { return platform_; }
  void make_current();
  void swap_buffers();
  void swap_interval(int interval);

 private:
  GLFWwindow* window_ = nullptr;
  std::string platform_;
  ViewInput input_;
};

}  // namespace sph::window
