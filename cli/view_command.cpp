// sph view: the simulation live in a GLFW window, on Vulkan (a swapchain) or OpenGL (a window
// context), vsync off by default. Keys: space pause, s single step, r reset, c next colouring
// field, escape quit; arrows or a left-button drag orbit a 3D view, the wheel zooms. The title
// shows steps/s and the frame time. The only command that opens a window (and touches GLFW).
#include <vulkan/vulkan.h>

#include "backend_opengl/gl.hpp"  // GLEW before GLFW, which must not include GL itself
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include "backend_opengl/gl_context.hpp"
#include "backend_opengl/opengl_backend.hpp"
#include "backend_vulkan/vulkan_backend.hpp"
#include "cli/draw_options.hpp"
#include "cli/options.hpp"
#include "cli/render_commands.hpp"
#include "cli/simulation_options.hpp"
#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::cli {

namespace {

using Clock = std::chrono::steady_clock;

thread_local std::string glfw_error;

// glfwInit / glfwTerminate for the Vulkan window (the OpenGL one is gl::GlfwContext's).
class GlfwLibrary {
 public:
  GlfwLibrary() {
    glfwSetErrorCallback([](int code, const char* text) { glfw_error = cat(text ? text : "?", " (0x", std::hex, code, ")"); });
    if (!glfwInit())
      throw Unsupported(cat("glfwInit failed: ", glfw_error.empty() ? "no reason given" : glfw_error,
                            "; sph view needs a display (run it under xvfb-run on a headless machine; sph render "
                            "needs none)"));
  }
  ~GlfwLibrary() { glfwTerminate(); }
  GlfwLibrary(const GlfwLibrary&) = delete;
  GlfwLibrary& operator=(const GlfwLibrary&) = delete;
};

// What the window's callbacks ask for; read and cleared once per frame.
struct Input {
  bool paused = false;
  bool reset = false;
  int single_steps = 0;
  bool next_field = false;
  double yaw = 0.0, pitch = 0.0;  // degrees to add
  double zoom = 1.0;              // factor on the orbit distance
  bool dragging = false;
  double cursor_x = 0.0, cursor_y = 0.0;
};

void install_callbacks(GLFWwindow* window, Input* input) {
  glfwSetWindowUserPointer(window, input);
  glfwSetKeyCallback(window, [](GLFWwindow* w, int key, int, int action, int) {
    auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
    if (action != GLFW_PRESS && action != GLFW_REPEAT) return;
    switch (key) {
      case GLFW_KEY_ESCAPE: glfwSetWindowShouldClose(w, GLFW_TRUE); break;
      case GLFW_KEY_SPACE:
        if (action == GLFW_PRESS) in->paused = !in->paused;
        break;
      case GLFW_KEY_S:
        in->paused = true;  // a single step stops a running simulation first
        ++in->single_steps;
        break;
      case GLFW_KEY_R: in->reset = true; break;
      case GLFW_KEY_C: in->next_field = true; break;
      case GLFW_KEY_LEFT: in->yaw -= 5.0; break;
      case GLFW_KEY_RIGHT: in->yaw += 5.0; break;
      case GLFW_KEY_UP: in->pitch += 5.0; break;
      case GLFW_KEY_DOWN: in->pitch -= 5.0; break;
      case GLFW_KEY_EQUAL:
      case GLFW_KEY_KP_ADD: in->zoom *= 0.9; break;
      case GLFW_KEY_MINUS:
      case GLFW_KEY_KP_SUBTRACT: in->zoom /= 0.9; break;
      default: break;
    }
  });
  glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int button, int action, int) {
    auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
    if (button == GLFW_MOUSE_BUTTON_LEFT) in->dragging = action == GLFW_PRESS;
    glfwGetCursorPos(w, &in->cursor_x, &in->cursor_y);
  });
  glfwSetCursorPosCallback(window, [](GLFWwindow* w, double x, double y) {
    auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
    if (in->dragging) {
      in->yaw -= 0.4 * (x - in->cursor_x);
      in->pitch += 0.4 * (y - in->cursor_y);
    }
    in->cursor_x = x;
    in->cursor_y = y;
  });
  glfwSetScrollCallback(window, [](GLFWwindow* w, double, double dy) {
    static_cast<Input*>(glfwGetWindowUserPointer(w))->zoom *= std::pow(0.9, dy);
  });
}

// One API's window: the backend, its window, and how one frame is stepped, drawn and shown.
class View {
 public:
  virtual ~View() = default;
  virtual GLFWwindow* window() const = 0;
  virtual Backend& backend() = 0;
  virtual void frame(int steps, const DrawSettings& settings) = 0;
  virtual std::string presentation() const = 0;
  std::pair<std::uint32_t, std::uint32_t> framebuffer_size() const {
    int w = 0, h = 0;
    glfwGetFramebufferSize(window(), &w, &h);
    return {static_cast<std::uint32_t>(std::max(w, 0)), static_cast<std::uint32_t>(std::max(h, 0))};
  }
};

class VulkanView final : public View {
 public:
  VulkanView(const BackendOptions& options, int width, int height, const std::string& title, bool vsync) {
    if (!glfwVulkanSupported())
      throw Unsupported("GLFW found no Vulkan loader with window-system support (glfwVulkanSupported)");
    glfwDefaultWindowHints();
    glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
    window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
    if (window_ == nullptr) throw Unsupported(cat("glfwCreateWindow failed: ", glfw_error));
    vulkan::WindowSurface surface;
    std::uint32_t count = 0;
    const char** names = glfwGetRequiredInstanceExtensions(&count);
    if (names == nullptr) throw Unsupported(cat("GLFW names no Vulkan surface extensions: ", glfw_error));
    for (std::uint32_t i = 0; i < count; ++i) surface.instance_extensions.emplace_back(names[i]);
    GLFWwindow* w = window_;
    surface.create_surface = [w](VkInstance instance) {
      VkSurfaceKHR s = VK_NULL_HANDLE;
      const VkResult r = glfwCreateWindowSurface(instance, w, nullptr, &s);
      if (r != VK_SUCCESS) throw Unsupported(cat("glfwCreateWindowSurface failed (VkResult ", r, "): ", glfw_error));
      return s;
    };
    surface.framebuffer_size = [w] {
      int fw = 0, fh = 0;
      glfwGetFramebufferSize(w, &fw, &fh);
      return VkExtent2D{static_cast<std::uint32_t>(std::max(fw, 0)), static_cast<std::uint32_t>(std::max(fh, 0))};
    };
    surface.vsync = vsync;
    backend_ = std::make_unique<vulkan::VulkanBackend>(options, std::move(surface));
  }
  ~VulkanView() override {
    backend_.reset();  // the surface before its window
    if (window_ != nullptr) glfwDestroyWindow(window_);
  }
  GLFWwindow* window() const override { return window_; }
  Backend& backend() override { return *backend_; }
  void frame(int steps, const DrawSettings& settings) override { backend_->present(steps, settings); }
  std::string presentation() const override { return cat("swapchain, present mode ", backend_->present_mode()); }

 private:
  GlfwLibrary glfw_;  // first: terminated last
  GLFWwindow* window_ = nullptr;
  std::unique_ptr<vulkan::VulkanBackend> backend_;
};

class OpenGLView final : public View {
 public:
  OpenGLView(const BackendOptions& options, int width, int height, const std::string& title, bool vsync)
      : vsync_(vsync) {
    gl::WindowSettings w;
    w.width = width;
    w.height = height;
    w.title = title;
    w.debug = options.validate;
    auto context = std::make_unique<gl::GlfwContext>(w);
    window_ = context->window();
    glfwSwapInterval(vsync ? 1 : 0);  // the context is current after construction
    backend_ = std::make_unique<OpenGLBackend>(std::move(context), options);
  }
  GLFWwindow* window() const override { return window_; }
  Backend& backend() override { return *backend_; }
  void frame(int steps, const DrawSettings& settings) override {
    const auto [w, h] = framebuffer_size();
    backend_->draw_to_window(steps, settings, w, h);
    glfwSwapBuffers(window_);
  }
  std::string presentation() const override { return cat("window context, swap interval ", vsync_ ? 1 : 0); }

 private:
  bool vsync_;
  GLFWwindow* window_ = nullptr;  // owned by the backend's context
  std::unique_ptr<OpenGLBackend> backend_;
};

class ViewCommand : public Subcommand {
 public:
  CLI::App* setup(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand("view", "Watch the simulation in a window (Vulkan swapchain or OpenGL window)");
    sim_.backend = "vulkan";
    sim_.add_to(*sub);
    draw_.add_to(*sub);
    sub->add_option("--frames", frames_text_, "quit after N frames (default: run until the window is closed)");
    sub->add_option("--steps-per-frame", steps_per_frame_text_, "simulation steps per frame (default 1)");
    sub->add_flag("--vsync", vsync_, "wait for vertical sync (default off: IMMEDIATE or MAILBOX)");
    sub->add_flag("--paused", paused_, "start paused (space runs, s steps once)");
    return sub;
  }

  int run() override {
    const std::int64_t frames = frames_text_.empty() ? 0 : parse_count(frames_text_, "--frames");
    if (!frames_text_.empty() && frames <= 0) throw InvalidInput(cat("--frames must be positive (got ", frames_text_, ")"));
    const std::int64_t per_frame = parse_count(steps_per_frame_text_, "--steps-per-frame");
    if (per_frame < 0 || per_frame > 100000)
      throw InvalidInput(cat("--steps-per-frame must be between 0 and 100000 (got ", steps_per_frame_text_, ")"));
    draw_.validate();
    if (sim_.backend != "vulkan" && sim_.backend != "opengl")
      throw InvalidInput(cat("sph view draws with a GPU API: --backend vulkan or opengl (got '", sim_.backend, "')"));
    const Scene scene = sim_.build();
    const ParticleState initial = with_density_and_pressure(scene);

    ValidationCounter messages(sim_.validate, "sph view: ");
    const std::string title = cat("sph view: ", scene.name, " (", sim_.backend, ")");
    const auto width = static_cast<int>(draw_.width()), height = static_cast<int>(draw_.height());
    std::unique_ptr<View> view;
    if (sim_.backend == "vulkan")
      view = std::make_unique<VulkanView>(sim_.backend_options(), width, height, title, vsync_);
    else
      view = std::make_unique<OpenGLView>(sim_.backend_options(), width, height, title, vsync_);
    Backend& backend = view->backend();
    backend.load(scene.config, initial);
    const DeviceInfo& dev = backend.device();
    std::printf("backend   %s: %s (%s%s)\n", dev.api.c_str(), dev.device.c_str(), dev.driver.c_str(),
                dev.software ? ", software: CPU numbers" : "");
    std::printf("scene     %s, preset %s, %dD, N = %lld, dt %.6g\n", scene.name.c_str(),
                std::string(to_string(scene.preset)).c_str(), scene.config->dimension,
                static_cast<long long>(scene.config->particles), scene.config->dt);
    std::printf("keys      space pause, s single step, r reset, c colour field, escape quit%s\n",
                draw_.orbit_camera(scene) ? "; arrows / drag orbit, wheel zooms" : "");
    std::fflush(stdout);

    Input input;
    input.paused = paused_;
    install_callbacks(view->window(), &input);
    OrbitCamera camera = draw_.orbit;
    ColorField field = draw_.field();
    auto [fw, fh] = view->framebuffer_size();
    DrawSettings settings = draw_.settings(scene, initial, std::max(fw, 1u), std::max(fh, 1u), field);
    std::printf("colour    %s\n", DrawOptions::describe(settings).c_str());

    std::int64_t frame_count = 0, step_count = 0, window_frames = 0, window_steps = 0;
    const auto start = Clock::now();
    auto window_start = start;
    while (!glfwWindowShouldClose(view->window())) {
      glfwPollEvents();
      if (input.reset) {
        backend.load(scene.config, initial);
        input.reset = false;
      }
      const bool view_changed = input.yaw != 0.0 || input.pitch != 0.0 || input.zoom != 1.0 || input.next_field;
      camera.yaw_deg += input.yaw;
      camera.pitch_deg = std::clamp(camera.pitch_deg + input.pitch, -89.0, 89.0);
      camera.distance = std::clamp(camera.distance * input.zoom, 1.05, 50.0);
      input.yaw = input.pitch = 0.0;
      input.zoom = 1.0;
      if (input.next_field) {
        field = static_cast<ColorField>((static_cast<int>(field) + 1) % 4);
        input.next_field = false;
      }
      const auto size = view->framebuffer_size();
      if (view_changed || size.first != settings.width || size.second != settings.height) {
        DrawOptions current = draw_;
        current.orbit = camera;
        const bool needs_state = field == ColorField::density || field == ColorField::pressure;
        settings = current.settings(scene, needs_state ? backend.read_state() : initial, std::max(size.first, 1u),
                                    std::max(size.second, 1u), field);
        if (view_changed) std::printf("colour    %s\n", DrawOptions::describe(settings).c_str());
      }
      int steps = static_cast<int>(per_frame);
      if (input.paused) {
        steps = input.single_steps > 0 ? 1 : 0;
        input.single_steps = std::max(0, input.single_steps - 1);
      }
      if (size.first == 0 || size.second == 0) {
        glfwWaitEventsTimeout(0.1);  // minimised: nothing to draw
        continue;
      }
      view->frame(steps, settings);
      ++frame_count, ++window_frames;
      step_count += steps, window_steps += steps;
      const double elapsed = std::chrono::duration<double>(Clock::now() - window_start).count();
      if (elapsed >= 0.5) {
        char text[256];
        std::snprintf(text, sizeof(text), "%s | %.1f steps/s, %.2f ms/frame | %s N=%lld%s", title.c_str(),
                      static_cast<double>(window_steps) / elapsed, 1e3 * elapsed / static_cast<double>(window_frames),
                      dev.device.c_str(), static_cast<long long>(scene.config->particles),
                      input.paused ? " | paused" : "");
        glfwSetWindowTitle(view->window(), text);
        window_start = Clock::now();
        window_frames = window_steps = 0;
      }
      if (frames > 0 && frame_count >= frames) break;
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    std::printf("viewer    %lld frames, %lld steps in %.3f s: %.2f steps/s, %.3f ms/frame (%s)\n",
                static_cast<long long>(frame_count), static_cast<long long>(step_count), seconds,
                seconds > 0 ? static_cast<double>(step_count) / seconds : 0.0,
                frame_count > 0 ? 1e3 * seconds / static_cast<double>(frame_count) : 0.0,
                view->presentation().c_str());
    view.reset();
    messages.check();
    return 0;
  }

 private:
  SimulationOptions sim_;
  DrawOptions draw_;
  std::string frames_text_;
  std::string steps_per_frame_text_ = "1";
  bool vsync_ = false;
  bool paused_ = false;
};

}  // namespace

std::unique_ptr<Subcommand> make_view_command() { return std::make_unique<ViewCommand>(); }

}  // namespace sph::cli
