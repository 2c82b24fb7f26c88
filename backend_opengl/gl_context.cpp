#include "backend_opengl/gl_context.hpp"

#include <map>
#include <mutex>
#include <string_view>

#define EGL_NO_X11  // the headless path must not see X11's headers or macros
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::gl {

namespace {

std::string_view egl_error_name(EGLint e) {
  switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_CURRENT_SURFACE: return "EGL_BAD_CURRENT_SURFACE";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_NATIVE_PIXMAP: return "EGL_BAD_NATIVE_PIXMAP";
    case EGL_BAD_NATIVE_WINDOW: return "EGL_BAD_NATIVE_WINDOW";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    case EGL_CONTEXT_LOST: return "EGL_CONTEXT_LOST";
    case EGL_BAD_DEVICE_EXT: return "EGL_BAD_DEVICE_EXT";
  }
  return "unknown EGL error";
}

std::string egl_failure(std::string_view call) { return cat(call, " failed: ", egl_error_name(eglGetError())); }

bool has_word(const char* list, std::string_view word) {
  if (list == nullptr) return false;
  std::string_view all(list);
  for (std::size_t pos = 0; pos < all.size();) {
    const std::size_t end = std::min(all.find(' ', pos), all.size());
    if (all.substr(pos, end - pos) == word) return true;
    pos = end + 1;
  }
  return false;
}

template <class F>
F egl_function(const char* name) {
  return reinterpret_cast<F>(eglGetProcAddress(name));
}

// EGL displays are per device and process-wide: eglTerminate would destroy the contexts of every
// other user of the display (another backend, a probe from `enumerate`). Initialisations are
// counted so that only the last user terminates.
std::mutex display_mutex;
std::map<EGLDisplay, int>& display_users() {
  static std::map<EGLDisplay, int> users;
  return users;
}

// Returns the display's EGL version, "1.5".
std::string acquire_display(EGLDisplay display, const std::string& platform) {
  std::lock_guard lock(display_mutex);
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor))
    throw Unsupported(cat(egl_failure("eglInitialize"), " on the EGL ", platform));
  ++display_users()[display];
  return cat(major, ".", minor);
}

void release_display(EGLDisplay display) {
  std::lock_guard lock(display_mutex);
  auto it = display_users().find(display);
  if (it == display_users().end()) return;
  if (--it->second == 0) {
    display_users().erase(it);
    eglTerminate(display);
  }
}

}  // namespace

std::vector<HeadlessDisplay> headless_displays() {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client == nullptr)
    throw Unsupported("EGL offers no client extensions (eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS) "
                      "returned nothing): no headless OpenGL");
  auto get_platform_display = egl_function<PFNEGLGETPLATFORMDISPLAYEXTPROC>("eglGetPlatformDisplayEXT");
  std::vector<HeadlessDisplay> out;

  if (has_word(client, "EGL_EXT_device_enumeration") && has_word(client, "EGL_EXT_platform_device") &&
      get_platform_display != nullptr) {
    auto query_devices = egl_function<PFNEGLQUERYDEVICESEXTPROC>("eglQueryDevicesEXT");
    auto query_device_string = egl_function<PFNEGLQUERYDEVICESTRINGEXTPROC>("eglQueryDeviceStringEXT");
    EGLint count = 0;
    if (query_devices != nullptr && query_devices(0, nullptr, &count) && count > 0) {
      std::vector<EGLDeviceEXT> devices(static_cast<std::size_t>(count));
      if (!query_devices(count, devices.data(), &count)) throw Unsupported(egl_failure("eglQueryDevicesEXT"));
      for (EGLint i = 0; i < count; ++i) {
        const auto device = devices[static_cast<std::size_t>(i)];
        EGLDisplay display = get_platform_display(EGL_PLATFORM_DEVICE_EXT, device, nullptr);
        if (display == EGL_NO_DISPLAY) continue;  // a device EGL lists but cannot open
        const char* ext = query_device_string != nullptr ? query_device_string(device, EGL_EXTENSIONS) : nullptr;
        out.push_back({display, cat("device platform, device ", i),
                       has_word(ext, "EGL_MESA_device_software")});
      }
    }
  }
  if (out.empty() && has_word(client, "EGL_MESA_platform_surfaceless") && get_platform_display != nullptr) {
    EGLDisplay display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display != EGL_NO_DISPLAY) out.push_back({display, "surfaceless platform (Mesa)", false});
  }
  if (out.empty())
    throw Unsupported(cat("EGL lists no device (EGL_EXT_device_enumeration + EGL_EXT_platform_device) "
                          "and no surfaceless platform (EGL_MESA_platform_surfaceless); client extensions: ",
                          client));
  return out;
}

EglContext::EglContext(const HeadlessDisplay& headless, bool debug)
    : platform_(headless.platform), software_device_(headless.software_device) {
  auto display = static_cast<EGLDisplay>(headless.display);
  platform_ = cat("EGL ", acquire_display(display, platform_), " ", platform_);
  display_ = display;
  try {
    const char* ext = eglQueryString(display, EGL_EXTENSIONS);
    for (const char* needed : {"EGL_KHR_create_context", "EGL_KHR_surfaceless_context"})
      if (!has_word(ext, needed)) throw Unsupported(cat("the EGL ", headless.platform, " lacks ", needed));
    // Compute needs no framebuffer, so no config; a display without EGL_KHR_no_config_context
    // gets any OpenGL-renderable config (the context is still made current with no surface).
    EGLConfig config = EGL_NO_CONFIG_KHR;
    if (!has_word(ext, "EGL_KHR_no_config_context") && !has_word(ext, "EGL_MESA_configless_context")) {
      const EGLint wanted[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_NONE};
      EGLint found = 0;
      if (!eglChooseConfig(display, wanted, &config, 1, &found) || found < 1)
        throw Unsupported(cat("the EGL ", headless.platform,
                              " has neither EGL_KHR_no_config_context nor an OpenGL config (eglChooseConfig)"));
    }
    if (!eglBindAPI(EGL_OPENGL_API)) throw Unsupported(egl_failure("eglBindAPI(EGL_OPENGL_API)"));

    // 4.6 has GL_ARB_gl_spirv in core; 4.5 with the extension is as good (llvmpipe refuses 4.6).
    std::string failures;
    for (const EGLint version_minor : {6, 5}) {
      const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION_KHR, 4,
                                   EGL_CONTEXT_MINOR_VERSION_KHR, version_minor,
                                   EGL_CONTEXT_OPENGL_PROFILE_MASK_KHR, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT_KHR,
                                   EGL_CONTEXT_FLAGS_KHR, debug ? EGL_CONTEXT_OPENGL_DEBUG_BIT_KHR : 0,
                                   EGL_NONE};
      context_ = eglCreateContext(display, config, EGL_NO_CONTEXT, attributes);
      if (context_ != EGL_NO_CONTEXT) break;
      failures += cat(failures.empty() ? "" : ", ", "4.", version_minor, ": ", egl_error_name(eglGetError()));
    }
    if (context_ == EGL_NO_CONTEXT)
      throw Unsupported(cat("eglCreateContext found no OpenGL 4.6 or 4.5 core context on the EGL ", headless.platform,
                            " (", failures, ")"));
    make_current();
  } catch (...) {
    if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display, context_);
    release_display(display);
    throw;
  }
}

EglContext::~EglContext() {
  auto display = static_cast<EGLDisplay>(display_);
  eglBindAPI(EGL_OPENGL_API);
  if (eglGetCurrentContext() == context_) eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(display, context_);
  release_display(display);
}

void EglContext::make_current() {
  // eglBindAPI is per thread; without it eglGetCurrentContext may answer for OpenGL ES.
  eglBindAPI(EGL_OPENGL_API);
  if (eglGetCurrentContext() == context_) return;
  if (!eglMakeCurrent(static_cast<EGLDisplay>(display_), EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
    throw Error(cat(egl_failure("eglMakeCurrent"), " (OpenGL context on the EGL ", platform_, ")"));
}

// ---- GLFW window (window/) ------------------------------------------------------------

GlfwContext::GlfwContext(const WindowSettings& settings) : window_(window::Api::opengl, settings) {}

void GlfwContext::make_current() { window_.make_current(); }

}  // namespace sph::gl
