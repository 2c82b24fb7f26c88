#include "backend_opengl/gl_view.hpp"

#include "backend_opengl/gl_context.hpp"
#include "backend_opengl/opengl_backend.hpp"
#include "core/format.hpp"

namespace sph::gl {

namespace {

class OpenGLView final : public LiveView {
 public:
  OpenGLView(const BackendOptions& options, const ViewSettings& settings) : vsync_(settings.vsync) {
    WindowSettings w;
    w.width = settings.width;
    w.height = settings.height;
    w.title = settings.title;
    w.debug = options.validate;
    auto context = std::make_unique<GlfwContext>(w);
    window_ = &context->window();
    window_->swap_interval(vsync_ ? 1 : 0);  // the context is current after construction
    backend_ = std::make_unique<OpenGLBackend>(std::move(context), options);
  }

  ViewWindow& window() override { return *window_; }
  Backend& backend() override { return *backend_; }
  void frame(int steps, const DrawSettings& settings) override {
    const auto [w, h] = window_->framebuffer_size();
    backend_->draw_to_window(steps, settings, w, h);
    window_->swap_buffers();
  }
  std::string presentation() const override { return cat("window context, swap interval ", vsync_ ? 1 : 0); }

 private:
  bool vsync_;
  window::Window* window_ = nullptr;  // owned by the backend's context
  std::unique_ptr<OpenGLBackend> backend_;
};

}  // namespace

std::unique_ptr<LiveView> open_view(const BackendOptions& options, const ViewSettings& settings) {
  return std::make_unique<OpenGLView>(options, settings);
}

}  // namespace sph::gl
