#include "backend_vulkan/check.hpp"

#include <string>

#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::vulkan {

std::string_view result_name(VkResult r) {
  switch (r) {
#define SPH_VK_RESULT(name) \
  case name: return #name;
    SPH_VK_RESULT(VK_SUCCESS)
    SPH_VK_RESULT(VK_NOT_READY)
    SPH_VK_RESULT(VK_TIMEOUT)
    SPH_VK_RESULT(VK_EVENT_SET)
    SPH_VK_RESULT(VK_EVENT_RESET)
    SPH_VK_RESULT(VK_INCOMPLETE)
    SPH_VK_RESULT(VK_ERROR_OUT_OF_HOST_MEMORY)
    SPH_VK_RESULT(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    SPH_VK_RESULT(VK_ERROR_INITIALIZATION_FAILED)
    SPH_VK_RESULT(VK_ERROR_DEVICE_LOST)
    SPH_VK_RESULT(VK_ERROR_MEMORY_MAP_FAILED)
    SPH_VK_RESULT(VK_ERROR_LAYER_NOT_PRESENT)
    SPH_VK_RESULT(VK_ERROR_EXTENSION_NOT_PRESENT)
    SPH_VK_RESULT(VK_ERROR_FEATURE_NOT_PRESENT)
    SPH_VK_RESULT(VK_ERROR_INCOMPATIBLE_DRIVER)
    SPH_VK_RESULT(VK_ERROR_TOO_MANY_OBJECTS)
    SPH_VK_RESULT(VK_ERROR_FORMAT_NOT_SUPPORTED)
    SPH_VK_RESULT(VK_ERROR_FRAGMENTED_POOL)
    SPH_VK_RESULT(VK_ERROR_UNKNOWN)
    SPH_VK_RESULT(VK_ERROR_OUT_OF_POOL_MEMORY)
    SPH_VK_RESULT(VK_ERROR_INVALID_EXTERNAL_HANDLE)
    SPH_VK_RESULT(VK_ERROR_FRAGMENTATION)
    SPH_VK_RESULT(VK_ERROR_INVALID_OPAQUE_CAPTURE_ADDRESS)
    SPH_VK_RESULT(VK_PIPELINE_COMPILE_REQUIRED)
    SPH_VK_RESULT(VK_ERROR_SURFACE_LOST_KHR)
    SPH_VK_RESULT(VK_ERROR_NATIVE_WINDOW_IN_USE_KHR)
    SPH_VK_RESULT(VK_SUBOPTIMAL_KHR)
    SPH_VK_RESULT(VK_ERROR_OUT_OF_DATE_KHR)
    SPH_VK_RESULT(VK_ERROR_INCOMPATIBLE_DISPLAY_KHR)
    SPH_VK_RESULT(VK_ERROR_VALIDATION_FAILED_EXT)
    SPH_VK_RESULT(VK_ERROR_INVALID_SHADER_NV)
    SPH_VK_RESULT(VK_ERROR_NOT_PERMITTED_KHR)
#undef SPH_VK_RESULT
    default: break;
  }
  return "an unknown VkResult";
}

void check(VkResult r, std::string_view call, std::string_view what) {
  if (r == VK_SUCCESS) return;
  std::string message = cat(call, " failed with ", result_name(r), " (", static_cast<int>(r), ")");
  if (!what.empty()) message += cat(" while ", what);
  switch (r) {
    case VK_ERROR_OUT_OF_HOST_MEMORY:
    case VK_ERROR_OUT_OF_DEVICE_MEMORY:
    case VK_ERROR_INCOMPATIBLE_DRIVER:
    case VK_ERROR_LAYER_NOT_PRESENT:
    case VK_ERROR_EXTENSION_NOT_PRESENT:
    case VK_ERROR_FEATURE_NOT_PRESENT:
    case VK_ERROR_TOO_MANY_OBJECTS:
      throw Unsupported(message);
    default:
      throw Error(message);
  }
}

std::string version_string(std::uint32_t v) {
  return cat(VK_API_VERSION_MAJOR(v), '.', VK_API_VERSION_MINOR(v), '.', VK_API_VERSION_PATCH(v));
}

}  // namespace sph::vulkan
