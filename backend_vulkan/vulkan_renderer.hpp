#pragma once
// The Vulkan particle renderer (private to backend_vulkan): one graphics pipeline per colouring
// field and point shape, specialised from the shared draw SPIR-V (kernels/draw), reading the
// simulation's storage buffers as vertex buffers; an offscreen colour + depth target; the
// barriers between the compute passes and the draw. Frame mode, draw(), read_image() and the
// viewer's swapchain frames all record through it.
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <vulkan/vulkan.h>

#include "backend_vulkan/device.hpp"
#include "backend_vulkan/handles.hpp"
#include "core/backend.hpp"
#include "kernels/draw/draw_shaders.hpp"

namespace sph::vulkan {

using RenderPass = DeviceObject<VkRenderPass, vkDestroyRenderPass>;
using Framebuffer = DeviceObject<VkFramebuffer, vkDestroyFramebuffer>;
using ImageHandle = DeviceObject<VkImage, vkDestroyImage>;
using ImageView = DeviceObject<VkImageView, vkDestroyImageView>;

// The offscreen image the particles are drawn into: RGBA8 (rows top to bottom, as read_image
// returns them) with a depth buffer for the 3D views.
inline constexpr VkFormat kColorFormat = VK_FORMAT_R8G8B8A8_UNORM;

// An image with its own memory and a view of it.
struct AttachmentImage {
  ImageHandle image;
  Memory memory;
  ImageView view;
};

struct RenderTarget {
  std::uint32_t width = 0, height = 0;
  AttachmentImage color, depth;
  Framebuffer framebuffer;
  explicit operator bool() const { return static_cast<bool>(framebuffer); }
};

// Uniform slots: 0 for frames() and draw(), the others for the viewer's frames in flight (a slot
// is written by the host only once the frame that last read it has finished).
inline constexpr std::size_t kFramesInFlight = 2;
inline constexpr std::size_t kUniformSlots = 1 + kFramesInFlight;

// What a draw reads from the simulation: the loaded program's buffers (the backend fills it in).
struct DrawInputs {
  VkBuffer position = VK_NULL_HANDLE;  // draw::kPositionBuffer
  VkBuffer field = VK_NULL_HANDLE;     // the buffer draw::field_source names for the colouring field
  std::uint32_t particles = 0;
  std::vector<float> box_outline;      // draw::box_outline_vertices of the loaded box (with box_outline)
  bool barriers = true;                // false: a planted misuse, the draw records none of its barriers
};

class Renderer {
 public:
  explicit Renderer(Device& device);

  // Throws InvalidInput / Unsupported for settings this device cannot draw.
  void check_settings(const DrawSettings& settings) const;
  // A target of this size (rebuilt when the size changes; the device must be idle then).
  // `transfer_src`: the render pass leaves the colour image ready to be copied or blitted.
  void ensure_target(RenderTarget& target, std::uint32_t width, std::uint32_t height, const std::string& what);
  void write_uniforms(std::size_t slot, const DrawSettings& settings);
  // Records the draw of the current state into `target`: the barrier that makes the compute
  // passes' writes visible to vertex input, the render pass, and the barrier that keeps the next
  // compute pass from overwriting what the draw still reads.
  void record_draw(VkCommandBuffer cb, const RenderTarget& target, std::size_t slot, const DrawSettings& settings,
                   const DrawInputs& inputs);
  // A cached command buffer of `frames` frames (each `record_step` + one draw into `offscreen`,
  // at most kMaxStepsPerCommandBuffer), recorded again when a setting it bakes in changes.
  // Frames follow each other inside one buffer, so synchronization validation checks the
  // hazards between one frame's draw and the next frame's compute passes at record time.
  VkCommandBuffer frame_commands(const DrawSettings& settings, int frames, const DrawInputs& inputs,
                                 const std::function<void(VkCommandBuffer)>& record_step);
  void forget_commands() {
    frame_buffers_.clear();
    outline_buffer = AllocatedBuffer{};  // the next load may have another box
  }
  // One draw of the current state into `offscreen`, submitted and waited for.
  void draw(const DrawSettings& settings, const DrawInputs& inputs);
  // The offscreen image as RGBA, rows top to bottom (needs a drawn frame).
  Image read_image();

  Device& device;
  VkFormat depth_format = VK_FORMAT_UNDEFINED;
  float max_point_size = 1.0f;
  RenderPass render_pass;
  DescriptorSetLayout set_layout;
  PipelineLayout pipeline_layout;
  DescriptorPool descriptor_pool;
  ShaderModule vertex_module, fragment_module;
  std::array<std::array<Pipeline, 2>, 4> pipelines;  // by ColorField, by round_points
  Pipeline outline_pipeline;                          // the box's edges: lines coloured per vertex
  AllocatedBuffer outline_buffer;                     // their vertices (draw::box_outline_vertices)
  std::uint32_t outline_vertices = 0;
  std::array<AllocatedBuffer, kUniformSlots> uniforms;
  std::array<VkDescriptorSet, kUniformSlots> sets{};  // freed with the pool
  RenderTarget offscreen;
  AllocatedBuffer image_readback;
  bool drawn = false;  // offscreen holds a frame (read_image)

 private:
  VkPipeline pipeline(ColorField field, bool round_points);
  VkPipeline create_pipeline(std::uint32_t field, bool round_points, bool outline, const std::string& what);
  AttachmentImage create_attachment(std::uint32_t width, std::uint32_t height, VkFormat format,
                                    VkImageUsageFlags usage, VkImageAspectFlags aspect, const std::string& what);

  std::vector<std::pair<int, CommandBuffer>> frame_buffers_;  // by frame count, most recently used last
  DrawSettings frame_settings_;  // what frame_buffers_ were recorded for
};

}  // namespace sph::vulkan
