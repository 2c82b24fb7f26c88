#pragma once
// `sph view` on Vulkan: a window (window/) whose surface the backend presents to through a
// swapchain. The factory's open_view (registration.cpp).
#include <memory>

#include "core/backend.hpp"

namespace sph::vulkan {

std::unique_ptr<LiveView> open_view(const BackendOptions& options, const ViewSettings& settings);

}  // namespace sph::vulkan
