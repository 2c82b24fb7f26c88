// The viewer's presentation path: the window's surface, a swapchain, and frames pipelined two in
// flight. Each frame records its steps, draws the particles into a window-sized offscreen target
// through the same render pass as frame mode, and blits that into the acquired swapchain image
// (the blit converts RGBA to whatever the surface uses, so the window shows the very pixels
// read_image and the PNG frames hold).
#include <algorithm>
#include <chrono>
#include <cstring>

#include "backend_vulkan/check.hpp"
#include "backend_vulkan/vulkan_window.hpp"
#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::vulkan {

namespace {

using Clock = std::chrono::steady_clock;

// A frame that does not finish in this long means a hung device (as for batches of steps).
constexpr std::uint64_t kFrameTimeoutNs = 60'000'000'000ull;

std::string_view present_mode_name(VkPresentModeKHR m) {
  switch (m) {
    case VK_PRESENT_MODE_IMMEDIATE_KHR: return "IMMEDIATE";
    case VK_PRESENT_MODE_MAILBOX_KHR: return "MAILBOX";
    case VK_PRESENT_MODE_FIFO_KHR: return "FIFO";
    case VK_PRESENT_MODE_FIFO_RELAXED_KHR: return "FIFO_RELAXED";
    default: return "other";
  }
}

VkImageMemoryBarrier image_barrier(VkImage image, VkAccessFlags src, VkAccessFlags dst, VkImageLayout from,
                                   VkImageLayout to) {
  VkImageMemoryBarrier b{};
  b.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER;
  b.srcAccessMask = src;
  b.dstAccessMask = dst;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  return b;
}

}  // namespace

Window::Window(VkInstance instance, WindowSurface window_spec) {
  VkSurfaceKHR made = window_spec.create_surface(instance);
  if (made == VK_NULL_HANDLE) throw Error("the window system returned no Vulkan surface");
  surface.instance = instance;
  surface.surface = made;
  spec = std::move(window_spec);
}

Image Window::captured_image(Device& device) {
  if (captured_fence == VK_NULL_HANDLE) {
    if (swapchain && !can_capture) throw Unsupported("this surface's images cannot be copied (no TRANSFER_SRC usage)");
    throw Error("vulkan backend: no presented frame was captured");
  }
  VkFence fence = captured_fence;
  check(vkWaitForFences(device.get(), 1, &fence, VK_TRUE, kFrameTimeoutNs), "vkWaitForFences",
        "waiting for the captured frame");
  device.invalidate(capture, "the capture");
  Image image;
  image.width = captured_extent.width;
  image.height = captured_extent.height;
  image.rgba.resize(std::size_t{image.width} * image.height * 4);
  std::memcpy(image.rgba.data(), capture.mapped, image.rgba.size());
  const bool bgra = format == VK_FORMAT_B8G8R8A8_UNORM || format == VK_FORMAT_B8G8R8A8_SRGB;
  if (bgra)
    for (std::size_t p = 0; p < image.rgba.size(); p += 4) std::swap(image.rgba[p], image.rgba[p + 2]);
  captured_fence = VK_NULL_HANDLE;
  return image;
}

std::string Window::present_mode() const {
  return swapchain ? std::string(present_mode_name(mode)) : std::string();
}

PresentTiming Window::present(Device& device, Renderer& g, int steps, const DrawSettings& settings,
                              const DrawInputs& inputs, const std::function<void(VkCommandBuffer, int)>& record_steps) {
  Window& w = *this;
  const VkDevice dev = device.get();
  const VkPhysicalDevice physical = device.physical();
  PresentTiming timing;
  const auto start = Clock::now();

  const VkExtent2D size = w.spec.framebuffer_size();
  if (size.width == 0 || size.height == 0) return timing;  // minimised: nothing to show
  DrawSettings s = settings;
  s.width = size.width;
  s.height = size.height;
  g.check_settings(s);

  if (!w.pool) {
    w.pool = device.create_command_pool(VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT, "for the viewer");
    for (auto& slot : w.slots) {
      slot.commands = device.allocate_commands(w.pool.get(), "for the viewer");
      slot.done = device.create_fence("for the viewer");
      slot.image_available = device.create_semaphore("for the viewer");
    }
  }

  Window::Slot& slot = w.slots[w.next];
  if (slot.in_flight) {
    VkFence fence = slot.done.get();
    const VkResult r = vkWaitForFences(dev, 1, &fence, VK_TRUE, kFrameTimeoutNs);
    if (r == VK_TIMEOUT || r == VK_ERROR_DEVICE_LOST) device.mark_lost();
    if (r == VK_TIMEOUT) throw Error("vulkan backend: a viewer frame did not finish within 60 s; the device looks hung");
    check(r, "vkWaitForFences", "waiting for a viewer frame");
    slot.in_flight = false;
  }

  auto rebuild = [&]() {
    check(vkDeviceWaitIdle(dev), "vkDeviceWaitIdle", "rebuilding the swapchain");
    for (auto& other : w.slots) other.in_flight = false;
    VkSurfaceCapabilitiesKHR caps;
    check(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(physical, w.surface.surface, &caps),
          "vkGetPhysicalDeviceSurfaceCapabilitiesKHR");
    if (!(caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_DST_BIT))
      throw Unsupported("this window's surface cannot be a transfer destination (the viewer blits into it)");
    VkExtent2D chosen = caps.currentExtent;
    if (chosen.width == UINT32_MAX) {
      chosen.width = std::clamp(size.width, caps.minImageExtent.width, caps.maxImageExtent.width);
      chosen.height = std::clamp(size.height, caps.minImageExtent.height, caps.maxImageExtent.height);
    }
    if (!w.swapchain) {
      // The surface's format: plain 8-bit UNORM (not sRGB) so the window shows the same bytes as
      // read_image; the blit swaps channels where the order differs.
      std::uint32_t count = 0;
      check(vkGetPhysicalDeviceSurfaceFormatsKHR(physical, w.surface.surface, &count, nullptr),
            "vkGetPhysicalDeviceSurfaceFormatsKHR");
      std::vector<VkSurfaceFormatKHR> formats(count);
      check(vkGetPhysicalDeviceSurfaceFormatsKHR(physical, w.surface.surface, &count, formats.data()),
            "vkGetPhysicalDeviceSurfaceFormatsKHR");
      if (formats.empty()) throw Unsupported("this window's surface offers no format");
      w.format = formats.front().format;
      for (const auto& f : formats)
        if (f.format == VK_FORMAT_B8G8R8A8_UNORM || f.format == VK_FORMAT_R8G8B8A8_UNORM) {
          w.format = f.format;
          break;
        }
      VkFormatProperties props;
      vkGetPhysicalDeviceFormatProperties(physical, w.format, &props);
      if (!(props.optimalTilingFeatures & VK_FORMAT_FEATURE_BLIT_DST_BIT))
        throw Unsupported(cat("this window's surface format (", static_cast<int>(w.format), ") is not a blit target"));
      std::uint32_t mode_count = 0;
      check(vkGetPhysicalDeviceSurfacePresentModesKHR(physical, w.surface.surface, &mode_count, nullptr),
            "vkGetPhysicalDeviceSurfacePresentModesKHR");
      std::vector<VkPresentModeKHR> modes(mode_count);
      check(vkGetPhysicalDeviceSurfacePresentModesKHR(physical, w.surface.surface, &mode_count, modes.data()),
            "vkGetPhysicalDeviceSurfacePresentModesKHR");
      // Without vsync the paper's way: IMMEDIATE, else MAILBOX; FIFO is always there.
      w.mode = VK_PRESENT_MODE_FIFO_KHR;
      if (!w.spec.vsync)
        for (VkPresentModeKHR wanted : {VK_PRESENT_MODE_IMMEDIATE_KHR, VK_PRESENT_MODE_MAILBOX_KHR})
          if (std::find(modes.begin(), modes.end(), wanted) != modes.end()) {
            w.mode = wanted;
            break;
          }
    }
    VkCompositeAlphaFlagBitsKHR alpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
    for (VkCompositeAlphaFlagBitsKHR a : {VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR, VK_COMPOSITE_ALPHA_INHERIT_BIT_KHR,
                                          VK_COMPOSITE_ALPHA_PRE_MULTIPLIED_BIT_KHR,
                                          VK_COMPOSITE_ALPHA_POST_MULTIPLIED_BIT_KHR})
      if (caps.supportedCompositeAlpha & a) {
        alpha = a;
        break;
      }
    std::uint32_t image_count = caps.minImageCount + 1;
    if (caps.maxImageCount != 0) image_count = std::min(image_count, caps.maxImageCount);
    VkSwapchainCreateInfoKHR info{};
    info.sType = VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR;
    info.surface = w.surface.surface;
    info.minImageCount = image_count;
    info.imageFormat = w.format;
    info.imageColorSpace = VK_COLOR_SPACE_SRGB_NONLINEAR_KHR;
    info.imageExtent = chosen;
    info.imageArrayLayers = 1;
    // TRANSFER_SRC only so that a test can read what was presented (never used otherwise).
    w.can_capture = (caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_SRC_BIT) != 0;
    info.imageUsage = VK_IMAGE_USAGE_TRANSFER_DST_BIT | (w.can_capture ? VK_IMAGE_USAGE_TRANSFER_SRC_BIT : 0);
    info.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
    info.preTransform = caps.currentTransform;
    info.compositeAlpha = alpha;
    info.presentMode = w.mode;
    info.clipped = VK_TRUE;
    info.oldSwapchain = w.swapchain.get();
    VkSwapchainKHR made = VK_NULL_HANDLE;
    check(vkCreateSwapchainKHR(dev, &info, nullptr, &made), "vkCreateSwapchainKHR",
          cat(chosen.width, " x ", chosen.height, " ", present_mode_name(w.mode)));
    w.swapchain = Swapchain(dev, made);  // the old one goes now (the device is idle)
    std::uint32_t count = 0;
    check(vkGetSwapchainImagesKHR(dev, made, &count, nullptr), "vkGetSwapchainImagesKHR");
    w.images.resize(count);
    check(vkGetSwapchainImagesKHR(dev, made, &count, w.images.data()), "vkGetSwapchainImagesKHR");
    w.render_finished.clear();
    for (std::uint32_t i = 0; i < count; ++i) w.render_finished.push_back(device.create_semaphore("for the viewer"));
    w.extent = chosen;
    w.stale = false;
    g.ensure_target(w.target, chosen.width, chosen.height, "window frame");
    timing.recreated = true;
  };

  if (!w.swapchain || w.stale || size.width != w.extent.width || size.height != w.extent.height) rebuild();

  std::uint32_t index = 0;
  for (int attempt = 0;; ++attempt) {
    const VkResult r =
        vkAcquireNextImageKHR(dev, w.swapchain.get(), kFrameTimeoutNs, slot.image_available.get(), VK_NULL_HANDLE, &index);
    if (r == VK_SUCCESS) break;
    if (r == VK_SUBOPTIMAL_KHR) {  // usable this time; rebuilt before the next frame
      w.stale = true;
      break;
    }
    if (r == VK_ERROR_OUT_OF_DATE_KHR && attempt == 0) {
      rebuild();
      continue;
    }
    check(r, "vkAcquireNextImageKHR", "acquiring a swapchain image");
  }

  g.write_uniforms(1 + w.next, s);
  s.width = w.extent.width;
  s.height = w.extent.height;
  VkCommandBuffer cb = slot.commands.get();
  check(vkResetCommandBuffer(cb, 0), "vkResetCommandBuffer", "a viewer frame");
  begin_commands(cb, VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT, "a viewer frame");
  if (steps > 0) record_steps(cb, steps);
  g.record_draw(cb, w.target, 1 + w.next, s, inputs);
  // The acquired image: its layout changes after the acquire semaphore's wait (at TRANSFER),
  // then the render pass's output is blitted in, then it goes to the presentation engine.
  const VkImage image = w.images[index];
  const VkImageMemoryBarrier to_transfer = image_barrier(image, 0, VK_ACCESS_TRANSFER_WRITE_BIT,
                                                         VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
  vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0, nullptr, 1,
                       &to_transfer);
  VkImageBlit blit{};
  blit.srcSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  blit.srcOffsets[1] = {static_cast<std::int32_t>(w.extent.width), static_cast<std::int32_t>(w.extent.height), 1};
  blit.dstSubresource = blit.srcSubresource;
  blit.dstOffsets[1] = blit.srcOffsets[1];
  vkCmdBlitImage(cb, w.target.color.image.get(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, image,
                 VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &blit, VK_FILTER_NEAREST);
  VkImageLayout layout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
  const bool capturing = w.capture_requested && w.can_capture;
  if (capturing) {
    const VkDeviceSize bytes = VkDeviceSize{w.extent.width} * w.extent.height * 4;
    if (w.capture.size < bytes)
      w.capture = device.create_buffer(bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, kReadbackMemory, "presented image");
    const VkImageMemoryBarrier to_source =
        image_barrier(image, VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_TRANSFER_READ_BIT,
                      VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
    vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0, nullptr,
                         1, &to_source);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {w.extent.width, w.extent.height, 1};
    vkCmdCopyImageToBuffer(cb, image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, w.capture.buffer.get(), 1, &region);
    const VkBufferMemoryBarrier to_host =
        buffer_barrier(w.capture.buffer.get(), VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_HOST_READ_BIT);
    vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 0, nullptr, 1, &to_host, 0,
                         nullptr);
    layout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    w.captured_extent = w.extent;
    w.captured_fence = slot.done.get();
    w.capture_requested = false;
  }
  const VkImageMemoryBarrier to_present =
      image_barrier(image, capturing ? VK_ACCESS_TRANSFER_READ_BIT : VK_ACCESS_TRANSFER_WRITE_BIT, 0, layout,
                    VK_IMAGE_LAYOUT_PRESENT_SRC_KHR);
  vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, 0, 0, nullptr, 0,
                       nullptr, 1, &to_present);
  end_commands(cb, "a viewer frame");

  const VkSemaphore wait_semaphore = slot.image_available.get();
  const VkPipelineStageFlags wait_stage = VK_PIPELINE_STAGE_TRANSFER_BIT;
  const VkSemaphore signal_semaphore = w.render_finished[index].get();
  VkSubmitInfo submit_info{};
  submit_info.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  submit_info.waitSemaphoreCount = 1;
  submit_info.pWaitSemaphores = &wait_semaphore;
  submit_info.pWaitDstStageMask = &wait_stage;
  submit_info.commandBufferCount = 1;
  submit_info.pCommandBuffers = &cb;
  submit_info.signalSemaphoreCount = 1;
  submit_info.pSignalSemaphores = &signal_semaphore;
  VkFence fence = slot.done.get();
  check(vkResetFences(dev, 1, &fence), "vkResetFences", "a viewer frame");
  const VkResult submitted = vkQueueSubmit(device.queue(), 1, &submit_info, fence);
  if (submitted == VK_ERROR_DEVICE_LOST) device.mark_lost();
  check(submitted, "vkQueueSubmit", "a viewer frame");
  slot.in_flight = true;

  VkPresentInfoKHR present_info{};
  present_info.sType = VK_STRUCTURE_TYPE_PRESENT_INFO_KHR;
  present_info.waitSemaphoreCount = 1;
  present_info.pWaitSemaphores = &signal_semaphore;
  present_info.swapchainCount = 1;
  VkSwapchainKHR presented_to = w.swapchain.get();
  present_info.pSwapchains = &presented_to;
  present_info.pImageIndices = &index;
  const VkResult presented = vkQueuePresentKHR(device.queue(), &present_info);
  if (presented == VK_ERROR_OUT_OF_DATE_KHR || presented == VK_SUBOPTIMAL_KHR)
    w.stale = true;
  else
    check(presented, "vkQueuePresentKHR", "presenting a viewer frame");
  w.next = (w.next + 1) % kFramesInFlight;
  timing.steps = steps;
  timing.cpu_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return timing;
}

}  // namespace sph::vulkan
