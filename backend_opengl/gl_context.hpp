#pragma once
// The OpenGL contexts the backend can run in. The headless path is EGL (the device platform, or
// Mesa's surfaceless platform where no device works) and never touches GLFW or X; the viewer
// runs the same backend in a GLFW window context. EGL and GLFW types stay out of this header
// (EGL's headers drag in X11's macros): handles are opaque pointers here.
#include <cstdint>
#include <string>
#include <vector>

#include "window/window.hpp"

namespace sph::gl {

// A context the backend makes current before every call it makes into GL.
class Context {
 public:
  virtual ~Context() = default;
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  virtual void make_current() = 0;
  // How the context was made, e.g. "EGL 1.5 device platform, device 0"; shown in DeviceInfo::driver.
  virtual std::string platform() const = 0;
  // The EGL device says it is a software rasteriser (EGL_MESA_device_software).
  virtual bool software_device() const { return false; }

 protected:
  Context() = default;
};

// An EGL display the headless path can open: one per EGL device, or the surfaceless platform.
struct HeadlessDisplay {
  void* display = nullptr;  // EGLDisplay, not yet initialised
  std::string platform;     // "device platform, device 0", "surfaceless platform (Mesa)"
  bool software_device = false;
};

// Every headless display EGL offers: its devices (EGL_EXT_device_enumeration +
// EGL_EXT_platform_device), and Mesa's surfaceless platform when no device is listed. Throws
// sph::Unsupported when EGL offers neither.
std::vector<HeadlessDisplay> headless_displays();

// A core-profile context on an EGL display with no config (EGL_KHR_no_config_context; else any
// OpenGL config) and no surface (EGL_KHR_surfaceless_context): 4.6 when the driver gives it,
// else 4.5. Current after construction.
class EglContext final : public Context {
 public:
  EglContext(const HeadlessDisplay& display, bool debug);
  ~EglContext() override;
  void make_current() override;
  std::string platform() const override { return platform_; }
  bool software_device() const override { return software_device_; }

 private:
  void* display_ = nullptr;  // EGLDisplay, initialised (counted: see gl_context.cpp)
  void* context_ = nullptr;  // EGLContext
  std::string platform_;
  bool software_device_ = false;
};

using WindowSettings = window::Settings;

// The context of a GLFW window (window/: core profile, 4.6 else 4.5), current after
// construction. The viewer drives the window (events, swap) through window(); the backend only
// computes and draws.
class GlfwContext final : public Context {
 public:
  explicit GlfwContext(const WindowSettings& settings);
  void make_current() override;
  std::string platform() const override { return window_.platform(); }
  window::Window& window() { return window_; }

 private:
  window::Window window_;
};

}  // namespace sph::gl
