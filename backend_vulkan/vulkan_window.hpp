#pragma once
// The viewer's window state (private to backend_vulkan; see vulkan_window.cpp): the surface, the
// swapchain and the frames in flight.
#include <array>
#include <functional>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "backend_vulkan/device.hpp"
#include "backend_vulkan/vulkan_backend.hpp"
#include "backend_vulkan/vulkan_renderer.hpp"

namespace sph::vulkan {

using Swapchain = DeviceObject<VkSwapchainKHR, vkDestroySwapchainKHR>;

// Owns the surface; declared first in Window so that it goes after the swapchain.
struct Surface {
  VkInstance instance = VK_NULL_HANDLE;
  VkSurfaceKHR surface = VK_NULL_HANDLE;
  Surface() = default;
  Surface(VkInstance i, VkSurfaceKHR s) : instance(i), surface(s) {}
  Surface(const Surface&) = delete;
  Surface& operator=(const Surface&) = delete;
  ~Surface() {
    if (surface != VK_NULL_HANDLE) vkDestroySurfaceKHR(instance, surface, nullptr);
  }
};

class Window {
 public:
  // Makes the window's surface on `instance` (right after the instance: the device's queue must
  // present to it).
  Window(VkInstance instance, WindowSurface spec);

  VkSurfaceKHR surface_handle() const { return surface.surface; }
  // `steps` steps (recorded by `record_steps`), then one draw of `inputs` into the next swapchain
  // image, presented; pipelined, kFramesInFlight frames in flight. DrawSettings' size is
  // ignored: the window's is used.
  PresentTiming present(Device& device, Renderer& renderer, int steps, const DrawSettings& settings,
                        const DrawInputs& inputs, const std::function<void(VkCommandBuffer, int)>& record_steps);
  std::string present_mode() const;  // "IMMEDIATE", "MAILBOX", "FIFO" (empty before present)
  // The next present() also copies the swapchain image it presents (after the blit, before
  // presentation) to the host; captured_image() returns it as RGBA, rows top to bottom, once
  // that frame has finished. Needs a surface that allows TRANSFER_SRC (tests read what the
  // window showed).
  void request_capture() { capture_requested = true; }
  Image captured_image(Device& device);

 private:
  Surface surface;  // first: destroyed last
  WindowSurface spec;
  // Everything below belongs to the device.
  Swapchain swapchain;
  VkFormat format = VK_FORMAT_UNDEFINED;
  VkExtent2D extent{0, 0};
  VkPresentModeKHR mode = VK_PRESENT_MODE_FIFO_KHR;
  std::vector<VkImage> images;             // owned by the swapchain
  std::vector<Semaphore> render_finished;  // one per swapchain image: presentation waits on it
  bool stale = false;                      // suboptimal or resized: rebuild before the next frame
  RenderTarget target;                     // window-sized offscreen image the frame is drawn into
  CommandPool pool;                        // resettable buffers, re-recorded every frame
  struct Slot {
    CommandBuffer commands;
    Fence done;
    Semaphore image_available;
    bool in_flight = false;
  };
  std::array<Slot, kFramesInFlight> slots;
  std::size_t next = 0;
  // request_capture
  bool capture_requested = false;
  bool can_capture = false;  // the surface allows TRANSFER_SRC
  AllocatedBuffer capture;
  VkExtent2D captured_extent{0, 0};
  VkFence captured_fence = VK_NULL_HANDLE;  // the frame that copied it
};

}  // namespace sph::vulkan
