// Registers the "vulkan" backend. The library is linked whole-archive (sph_all_backends), so this
// object's constructor runs in every executable.
#include "backend_vulkan/instance.hpp"
#include "backend_vulkan/vulkan_backend.hpp"
#include "backend_vulkan/vulkan_view.hpp"

namespace sph::vulkan {
namespace {

std::vector<DeviceInfo> enumerate_devices() {
  const Instance instance(false);
  std::vector<DeviceInfo> out;
  for (const PhysicalDevice& d : instance.devices()) out.push_back(d.info);
  return out;
}

const BackendRegistrar registrar{BackendFactory{
    "vulkan", "Vulkan compute, headless (the shared SPIR-V kernels)",
    [](const BackendOptions& options) -> std::unique_ptr<Backend> { return std::make_unique<VulkanBackend>(options); },
    enumerate_devices, vulkan_tuning_keys(), open_view}};

}  // namespace
}  // namespace sph::vulkan
