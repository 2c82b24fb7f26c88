#include "backend_vulkan/vulkan_view.hpp"

#include "backend_vulkan/vulkan_backend.hpp"
#include "core/format.hpp"
#include "window/vulkan_surface.hpp"
#include "window/window.hpp"

namespace sph::vulkan {

namespace {

window::Settings window_settings(const ViewSettings& s) {
  window::Settings w;
  w.width = s.width;
  w.height = s.height;
  w.title = s.title;
  return w;
}

class VulkanView final : public LiveView {
 public:
  VulkanView(const BackendOptions& options, const ViewSettings& settings)
      : window_(window::Api::vulkan, window_settings(settings)) {
    WindowSurface surface;
    surface.instance_extensions = window::vulkan_instance_extensions();
    const window::Window* w = &window_;
    surface.create_surface = [w](VkInstance instance) { return window::create_vulkan_surface(*w, instance); };
    surface.framebuffer_size = [w] {
      const auto [width, height] = w->framebuffer_size();
      return VkExtent2D{width, height};
    };
    surface.vsync = settings.vsync;
    backend_ = std::make_unique<VulkanBackend>(options, std::move(surface));
  }

  ViewWindow& window() override { return window_; }
  Backend& backend() override { return *backend_; }
  void frame(int steps, const DrawSettings& settings) override { backend_->present(steps, settings); }
  std::string presentation() const override { return cat("swapchain, present mode ", backend_->present_mode()); }

 private:
  window::Window window_;  // first: outlives the backend and its surface
  std::unique_ptr<VulkanBackend> backend_;
};

}  // namespace

std::unique_ptr<LiveView> open_view(const BackendOptions& options, const ViewSettings& settings) {
  return std::make_unique<VulkanView>(options, settings);
}

}  // namespace sph::vulkan
