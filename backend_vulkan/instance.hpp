#pragma once
// The headless Vulkan instance (no surface extensions), optional validation (Khronos layer with
// synchronization validation, messages forwarded to sph::report_backend_message), and the
// description and choice of physical devices.
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <vulkan/vulkan.h>

#include "core/backend.hpp"

namespace sph::vulkan {

struct PhysicalDevice {
  VkPhysicalDevice handle = VK_NULL_HANDLE;
  VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
  std::uint32_t api_version = 0;
  DeviceInfo info;
};

class Instance {
 public:
  // Throws Unsupported("no Vulkan device ...") when the loader finds no driver, and Unsupported
  // when validation is asked for but the layer or its extensions are not installed.
  // `window_extensions`: the surface extensions a window system needs (the viewer's; empty, the
  // default, keeps the instance headless). Unsupported names the one the loader lacks.
  explicit Instance(bool validate, const std::vector<std::string>& window_extensions = {});
  ~Instance();
  // Callbacks hold a pointer to this object: it never moves.
  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;

  VkInstance get() const { return instance_; }
  bool validating() const { return validate_; }
  std::uint32_t api_version() const { return api_version_; }  // the version the instance was created for

  // Every physical device in the loader's order (the order `--device` indices refer to).
  std::vector<PhysicalDevice> devices() const;

  // Names an object for validation messages (no-op unless validating).
  void name_object(VkDevice device, VkObjectType type, std::uint64_t handle, const std::string& name) const;

  struct MessengerState;  // what the debug callback needs (defined in instance.cpp)

 private:
  bool validate_ = false;
  std::uint32_t api_version_ = VK_API_VERSION_1_0;
  std::unique_ptr<MessengerState> messenger_state_;
  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  PFN_vkSetDebugUtilsObjectNameEXT set_object_name_ = nullptr;
};

DeviceInfo describe_device(VkPhysicalDevice device, std::uint32_t instance_api_version);

// The device to use, by the rule every backend shares (sph::select_device): an index, a name
// substring or (empty selector) the best, ranked by type: discrete, integrated, virtual, CPU,
// other; the loader's order breaks ties. Throws InvalidInput listing the devices when nothing
// matches.
std::size_t select_device(const std::vector<PhysicalDevice>& devices, std::string_view selector);

}  // namespace sph::vulkan
