#include "backend_vulkan/instance.hpp"

#include <algorithm>
#include <cstring>
#include <utility>

#include "backend_vulkan/check.hpp"
#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::vulkan {

namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";
// Named here rather than through vulkan_beta.h, which this build does not enable.
constexpr const char* kPortabilitySubset = "VK_KHR_portability_subset";

bool has_extension(const std::vector<VkExtensionProperties>& list, const char* name) {
  return std::any_of(list.begin(), list.end(),
                     [&](const VkExtensionProperties& e) { return std::strcmp(e.extensionName, name) == 0; });
}

std::vector<VkExtensionProperties> instance_extensions(const char* layer) {
  std::uint32_t count = 0;
  check(vkEnumerateInstanceExtensionProperties(layer, &count, nullptr), "vkEnumerateInstanceExtensionProperties");
  std::vector<VkExtensionProperties> list(count);
  check(vkEnumerateInstanceExtensionProperties(layer, &count, list.data()), "vkEnumerateInstanceExtensionProperties");
  list.resize(count);
  return list;
}

std::string_view type_name(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
    default: return "other";
  }
}

int type_rank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
    default: return 4;
  }
}

// Drivers encode their own versions in driverVersion when VkPhysicalDeviceDriverProperties is
// not available; NVIDIA's scheme is the one commonly met on Linux.
std::string driver_version_fallback(const VkPhysicalDeviceProperties& p) {
  const std::uint32_t v = p.driverVersion;
  if (p.vendorID == 0x10DE)
    return cat("NVIDIA ", (v >> 22) & 0x3ff, '.', (v >> 14) & 0xff, '.', (v >> 6) & 0xff);
  return cat("vendor 0x", std::hex, p.vendorID, std::dec, " driver ", version_string(v));
}

}  // namespace

// During vkCreateInstance messages are kept (they explain a failure, or are forwarded once the
// instance exists); afterwards they go straight to report_backend_message.
struct Instance::MessengerState {
  bool capturing = true;
  std::vector<std::string> captured;
};

namespace {

VKAPI_ATTR VkBool32 VKAPI_CALL on_debug_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                VkDebugUtilsMessageTypeFlagsEXT types,
                                                const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  auto* state = static_cast<Instance::MessengerState*>(user);
  const char* what = (types & VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT) ? "performance warning"
                     : (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) ? "error"
                                                                                  : "warning";
  std::string message = cat("vulkan validation ", what, ": ", data && data->pMessage ? data->pMessage : "(empty)");
  if (state && state->capturing)
    state->captured.push_back(std::move(message));
  else
    report_backend_message(message);
  return VK_FALSE;  // never abort the call: the test decides what a message means
}

}  // namespace

Instance::Instance(bool validate, const std::vector<std::string>& window_extensions)
    : validate_(validate), messenger_state_(std::make_unique<MessengerState>()) {
  std::uint32_t loader_version = VK_API_VERSION_1_0;
  check(vkEnumerateInstanceVersion(&loader_version), "vkEnumerateInstanceVersion");
  // 1.1 gives vkGetPhysicalDeviceProperties2 (driver names); nothing here needs more than 1.3.
  api_version_ = std::min<std::uint32_t>(loader_version, VK_API_VERSION_1_3);

  const auto available = instance_extensions(nullptr);
  std::vector<const char*> extensions;
  std::vector<const char*> layers;
  VkInstanceCreateFlags flags = 0;
  // Lets the loader report portability drivers (MoltenVK); no surface extensions: headless.
  if (has_extension(available, VK_KHR_PORTABILITY_ENUMERATION_EXTENSION_NAME)) {
    extensions.push_back(VK_KHR_PORTABILITY_ENUMERATION_EXTENSION_NAME);
    flags |= VK_INSTANCE_CREATE_ENUMERATE_PORTABILITY_BIT_KHR;
  }
  for (const std::string& name : window_extensions) {
    if (!has_extension(available, name.c_str()))
      throw Unsupported(cat("the Vulkan loader offers no ", name, ", which this window system needs"));
    extensions.push_back(name.c_str());
  }

  VkDebugUtilsMessengerCreateInfoEXT messenger_info{};
  messenger_info.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT;
  messenger_info.messageSeverity =
      VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  messenger_info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                               VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                               VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  messenger_info.pfnUserCallback = on_debug_message;
  messenger_info.pUserData = messenger_state_.get();

  const VkValidationFeatureEnableEXT enabled_features[] = {
      VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT};
  VkValidationFeaturesEXT validation_features{};
  validation_features.sType = VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT;
  validation_features.enabledValidationFeatureCount = 1;
  validation_features.pEnabledValidationFeatures = enabled_features;

  const void* next = nullptr;
  if (validate_) {
    std::uint32_t count = 0;
    check(vkEnumerateInstanceLayerProperties(&count, nullptr), "vkEnumerateInstanceLayerProperties");
    std::vector<VkLayerProperties> installed(count);
    check(vkEnumerateInstanceLayerProperties(&count, installed.data()), "vkEnumerateInstanceLayerProperties");
    installed.resize(count);
    const bool have_layer = std::any_of(installed.begin(), installed.end(), [](const VkLayerProperties& l) {
      return std::strcmp(l.layerName, kValidationLayer) == 0;
    });
    if (!have_layer)
      throw Unsupported(cat("validation was requested but the Vulkan validation layer ", kValidationLayer,
                            " is not installed (Debian: apt install vulkan-validationlayers)"));
    const auto layer_extensions = instance_extensions(kValidationLayer);
    for (const char* name : {VK_EXT_DEBUG_UTILS_EXTENSION_NAME, VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME})
      if (!has_extension(layer_extensions, name) && !has_extension(available, name))
        throw Unsupported(cat("validation was requested but ", kValidationLayer, " does not offer ", name,
                              " (synchronization validation needs it; update the layer)"));
    layers.push_back(kValidationLayer);
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    extensions.push_back(VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
    // Chained so that vkCreateInstance / vkDestroyInstance are covered too.
    validation_features.pNext = &messenger_info;
    next = &validation_features;
  }

  VkApplicationInfo app{};
  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.pApplicationName = "sph-bench";
  app.applicationVersion = VK_MAKE_API_VERSION(0, 0, 1, 0);
  app.pEngineName = "sph-bench";
  app.engineVersion = VK_MAKE_API_VERSION(0, 0, 1, 0);
  app.apiVersion = api_version_;

  VkInstanceCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  info.pNext = next;
  info.flags = flags;
  info.pApplicationInfo = &app;
  info.enabledLayerCount = static_cast<std::uint32_t>(layers.size());
  info.ppEnabledLayerNames = layers.data();
  info.enabledExtensionCount = static_cast<std::uint32_t>(extensions.size());
  info.ppEnabledExtensionNames = extensions.data();

  const VkResult created = vkCreateInstance(&info, nullptr, &instance_);
  messenger_state_->capturing = false;
  const auto captured = std::exchange(messenger_state_->captured, {});
  if (created == VK_ERROR_INCOMPATIBLE_DRIVER)
    throw Unsupported(
        "no Vulkan device: the Vulkan loader found no usable driver (vkCreateInstance returned "
        "VK_ERROR_INCOMPATIBLE_DRIVER); install one (e.g. mesa-vulkan-drivers) or check VK_ICD_FILENAMES / "
        "VK_DRIVER_FILES");
  if (created != VK_SUCCESS && !captured.empty())
    check(created, "vkCreateInstance", cat("creating the instance (first loader/layer message: ", captured.front(), ")"));
  check(created, "vkCreateInstance", "creating the instance");
  for (const auto& m : captured) report_backend_message(m);

  if (validate_) {
    auto create_messenger = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
    set_object_name_ = reinterpret_cast<PFN_vkSetDebugUtilsObjectNameEXT>(
        vkGetInstanceProcAddr(instance_, "vkSetDebugUtilsObjectNameEXT"));
    if (!create_messenger) {
      vkDestroyInstance(instance_, nullptr);
      throw Unsupported("validation was requested but vkCreateDebugUtilsMessengerEXT is not available");
    }
    const VkResult r = create_messenger(instance_, &messenger_info, nullptr, &messenger_);
    if (r != VK_SUCCESS) {
      vkDestroyInstance(instance_, nullptr);
      check(r, "vkCreateDebugUtilsMessengerEXT");
    }
  }
}

Instance::~Instance() {
  if (messenger_ != VK_NULL_HANDLE) {
    auto destroy_messenger = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy_messenger) destroy_messenger(instance_, messenger_, nullptr);
  }
  vkDestroyInstance(instance_, nullptr);
}

std::vector<PhysicalDevice> Instance::devices() const {
  std::uint32_t count = 0;
  check(vkEnumeratePhysicalDevices(instance_, &count, nullptr), "vkEnumeratePhysicalDevices");
  std::vector<VkPhysicalDevice> handles(count);
  VkResult r = vkEnumeratePhysicalDevices(instance_, &count, handles.data());
  if (r != VK_INCOMPLETE) check(r, "vkEnumeratePhysicalDevices");
  handles.resize(count);
  std::vector<PhysicalDevice> out;
  for (VkPhysicalDevice h : handles) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(h, &p);
    out.push_back(PhysicalDevice{h, p.deviceType, p.apiVersion, describe_device(h, api_version_)});
  }
  return out;
}

void Instance::name_object(VkDevice device, VkObjectType type, std::uint64_t handle, const std::string& name) const {
  if (!set_object_name_ || handle == 0) return;
  VkDebugUtilsObjectNameInfoEXT info{};
  info.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_OBJECT_NAME_INFO_EXT;
  info.objectType = type;
  info.objectHandle = handle;
  info.pObjectName = name.c_str();
  check(set_object_name_(device, &info), "vkSetDebugUtilsObjectNameEXT", name);
}

DeviceInfo describe_device(VkPhysicalDevice device, std::uint32_t instance_api_version) {
  VkPhysicalDeviceProperties p;
  vkGetPhysicalDeviceProperties(device, &p);
  DeviceInfo info;
  info.api = "vulkan";
  info.api_version = version_string(p.apiVersion);
  info.device = p.deviceName;
  info.software = p.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;

  std::uint32_t count = 0;
  check(vkEnumerateDeviceExtensionProperties(device, nullptr, &count, nullptr), "vkEnumerateDeviceExtensionProperties");
  std::vector<VkExtensionProperties> extensions(count);
  check(vkEnumerateDeviceExtensionProperties(device, nullptr, &count, extensions.data()),
        "vkEnumerateDeviceExtensionProperties");
  extensions.resize(count);
  const bool props2 = instance_api_version >= VK_API_VERSION_1_1 && p.apiVersion >= VK_API_VERSION_1_1;
  if (props2 && (p.apiVersion >= VK_API_VERSION_1_2 || has_extension(extensions, VK_KHR_DRIVER_PROPERTIES_EXTENSION_NAME))) {
    VkPhysicalDeviceDriverProperties driver{};
    driver.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES;
    VkPhysicalDeviceProperties2 p2{};
    p2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
    p2.pNext = &driver;
    vkGetPhysicalDeviceProperties2(device, &p2);
    info.driver = cat(driver.driverName, ' ', driver.driverInfo);
  } else {
    info.driver = driver_version_fallback(p);
  }

  const VkPhysicalDeviceLimits& l = p.limits;
  info.limits.max_workgroup_size_x = l.maxComputeWorkGroupSize[0];
  info.limits.max_workgroup_invocations = l.maxComputeWorkGroupInvocations;
  for (int a = 0; a < 3; ++a) info.limits.max_workgroup_count[a] = l.maxComputeWorkGroupCount[a];
  info.limits.max_storage_buffer_bytes = l.maxStorageBufferRange;
  info.limits.max_shared_memory_bytes = l.maxComputeSharedMemorySize;
  info.limits.max_storage_blocks_per_kernel = l.maxPerStageDescriptorStorageBuffers;
  VkPhysicalDeviceMemoryProperties memory;
  vkGetPhysicalDeviceMemoryProperties(device, &memory);
  for (std::uint32_t h = 0; h < memory.memoryHeapCount; ++h)
    if (memory.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
      info.limits.device_memory_bytes = std::max<std::uint64_t>(info.limits.device_memory_bytes, memory.memoryHeaps[h].size);
  return info;
}

std::size_t select_device(const std::vector<PhysicalDevice>& devices, std::string_view selector) {
  if (devices.empty())
    throw Unsupported("no Vulkan device: the Vulkan loader lists no physical device");
  std::vector<DeviceCandidate> candidates;
  for (const auto& d : devices)
    candidates.push_back({d.info.device, type_rank(d.type), cat(d.info.device, " (", type_name(d.type), ')')});
  return sph::select_device("Vulkan", candidates, selector);
}

}  // namespace sph::vulkan
