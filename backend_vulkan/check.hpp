#pragma once
// VkResult checking: every call's result goes through check(), which throws an sph::Error naming
// the call, the VkResult and what was being done, so a user sees one actionable sentence.
#include <cstdint>
#include <string>
#include <string_view>

#include <vulkan/vulkan.h>

namespace sph::vulkan {

// The enumerant's name, e.g. "VK_ERROR_OUT_OF_DEVICE_MEMORY".
std::string_view result_name(VkResult result);

// Throws unless `result` is VK_SUCCESS: Unsupported for results that mean "this machine cannot"
// (out of memory, missing driver, layer, extension or feature), Error otherwise.
void check(VkResult result, std::string_view call, std::string_view what = {});

// "1.3.230" from a packed Vulkan version.
std::string version_string(std::uint32_t packed);

}  // namespace sph::vulkan
