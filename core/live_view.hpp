#pragma once
// The live view (`sph view`): a backend showing its simulation in a window, opened by the
// backend's factory (BackendFactory::open_view), and the window as the viewer's loop drives it.
// Nothing here depends on a window system: window/ (GLFW) implements ViewWindow, each GPU
// backend implements LiveView.
#include <cstdint>
#include <string>
#include <utility>

namespace sph {

class Backend;
struct DrawSettings;

// What the keys and the mouse asked for; the viewer reads it once per frame and clears what it
// has done.
struct ViewInput {
  bool paused = false;
  bool reset = false;
  int single_steps = 0;
  bool next_field = false;
  double yaw = 0.0, pitch = 0.0;  // degrees to add
  double zoom = 1.0;              // factor on the orbit distance
  bool dragging = false;
  double cursor_x = 0.0, cursor_y = 0.0;
};

// A window on screen, as the viewer's loop sees it.
class ViewWindow {
 public:
  virtual ~ViewWindow() = default;
  virtual bool should_close() const = 0;
  virtual void poll_events() = 0;                // what arrives updates input()
  virtual void wait_events(double seconds) = 0;  // until an event or the timeout (a minimised window)
  virtual std::pair<std::uint32_t, std::uint32_t> framebuffer_size() const = 0;  // pixels, 0 x 0 minimised
  virtual void set_title(const std::string& title) = 0;
  virtual ViewInput& input() = 0;

 protected:
  ViewWindow() = default;
  ViewWindow(const ViewWindow&) = delete;
  ViewWindow& operator=(const ViewWindow&) = delete;
};

// The window the viewer asks for.
struct ViewSettings {
  int width = 1000, height = 1000;
  std::string title = "sph view";
  bool vsync = false;  // off: frames as fast as they come (IMMEDIATE or MAILBOX, swap interval 0)
};

// One backend drawing into one window.
class LiveView {
 public:
  virtual ~LiveView() = default;
  virtual ViewWindow& window() = 0;
  virtual Backend& backend() = 0;
  // `steps` steps, then one draw of the particles into the window, shown. DrawSettings' size is
  // ignored: the window's framebuffer is used.
  virtual void frame(int steps, const DrawSettings& draw) = 0;
  // How frames reach the screen ("swapchain, present mode IMMEDIATE"), for the summary.
  virtual std::string presentation() const = 0;

 protected:
  LiveView() = default;
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;
};

}  // namespace sph
