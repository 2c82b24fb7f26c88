// sph view: the simulation live in a window, on any backend whose factory opens one
// (BackendFactory::open_view: Vulkan presents through a swapchain, OpenGL draws in a window
// context), vsync off by default. Keys (window/window.cpp): space pause, s single step, r reset,
// c next colouring field, escape quit; arrows or a left-button drag orbit a 3D view, the wheel
// zooms. The title shows steps/s and the frame time.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include "cli/commands.hpp"
#include "cli/draw_options.hpp"
#include "cli/simulation_options.hpp"
#include "core/backend.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "core/parse.hpp"

namespace sph::cli {

namespace {

using Clock = std::chrono::steady_clock;

// The factory of `name` if it opens windows; else InvalidInput naming those that do.
const BackendFactory& viewer_factory(const std::string& name) {
  const BackendFactory* found = nullptr;
  std::string viewers;
  for (const auto& f : BackendRegistry::instance().all()) {
    if (!f.open_view) continue;
    viewers += (viewers.empty() ? "" : " or ") + f.name;
    if (f.name == name) found = &f;
  }
  if (found == nullptr)
    throw InvalidInput(cat("sph view draws with a GPU API: --backend ", viewers, " (got '", name, "')"));
  return *found;
}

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
    const BackendFactory& factory = viewer_factory(sim_.backend);
    const Scene scene = sim_.build();
    const ParticleState initial = with_density_and_pressure(scene);

    ValidationCounter messages(sim_.validate, "sph view: ");
    const std::string title = cat("sph view: ", scene.name, " (", sim_.backend, ")");
    ViewSettings window_settings;
    window_settings.width = static_cast<int>(draw_.width());
    window_settings.height = static_cast<int>(draw_.height());
    window_settings.title = title;
    window_settings.vsync = vsync_;
    std::unique_ptr<LiveView> view = factory.open_view(sim_.backend_options(), window_settings);
    ViewWindow& window = view->window();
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

    ViewInput& input = window.input();
    input.paused = paused_;
    OrbitCamera camera = draw_.orbit;
    ColorField field = draw_.field();
    auto [fw, fh] = window.framebuffer_size();
    DrawSettings settings = draw_.settings(scene, initial, std::max(fw, 1u), std::max(fh, 1u), field);
    std::printf("colour    %s\n", DrawOptions::describe(settings).c_str());

    std::int64_t frame_count = 0, step_count = 0, window_frames = 0, window_steps = 0;
    const auto start = Clock::now();
    auto window_start = start;
    while (!window.should_close()) {
      window.poll_events();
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
      const auto size = window.framebuffer_size();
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
        window.wait_events(0.1);  // minimised: nothing to draw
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
        window.set_title(text);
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
