#pragma once
// The Vulkan compute backend: executes kernels::Program (the SPIR-V modules, buffers and passes
// both GPU backends share) on one Vulkan device, headless.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "backend_vulkan/handles.hpp"
#include "backend_vulkan/instance.hpp"
#include "core/backend.hpp"
#include "shaders/kernels.hpp"

namespace sph::vulkan {

// Steps recorded into one command buffer at most (the default of the vk_steps_per_cb tuning key).
// A batch of k steps re-submits a cached buffer of this many steps k / kMaxStepsPerCommandBuffer
// times plus one buffer for the remainder, so the recording cost is paid once per distinct batch
// size, not per step.
inline constexpr int kMaxStepsPerCommandBuffer = 256;
// Steps per profiled submission (VulkanBackend::profile): two timestamps per pass and step.
inline constexpr int kProfileChunkSteps = 64;

// The tuning keys VulkanBackend::load accepts (experiments that isolate where time goes).
const std::vector<TuningKey>& vulkan_tuning_keys();

// The 32-bit word repeated in guard regions (BackendOptions::guard_bytes): a NaN pattern no kernel
// result reproduces, so any write into a guard changes at least one byte.
inline constexpr std::uint32_t kGuardPattern = 0x7fa5a5a5u;

// What a window system (the viewer's GLFW window) supplies so that the backend can present:
// nothing here depends on GLFW, and a backend made without it stays headless.
struct WindowSurface {
  std::vector<std::string> instance_extensions;               // e.g. VK_KHR_surface, VK_KHR_xcb_surface
  std::function<VkSurfaceKHR(VkInstance)> create_surface;     // throws sph::Error on failure
  std::function<VkExtent2D()> framebuffer_size;               // the window's size in pixels now
  bool vsync = false;  // false: IMMEDIATE, else MAILBOX, else FIFO (what the surface offers)
};

// The timing of one presented frame of the viewer (host clock).
struct PresentTiming {
  int steps = 0;
  double cpu_seconds = 0.0;  // recording and submission
  bool recreated = false;    // the swapchain was rebuilt for this frame (resize, out of date)
};

class VulkanBackend final : public Backend {
 public:
  // Creates the instance (validation per options), picks the device and creates the compute
  // queue. Throws Unsupported("no Vulkan device ...") when there is none, InvalidInput when the
  // device selector matches nothing.
  explicit VulkanBackend(const BackendOptions& options) : VulkanBackend(options, WindowSurface{}) {}
  // The viewer's backend: the instance gets the window system's surface extensions, the queue
  // must also present to its surface, and present() draws into a swapchain.
  VulkanBackend(const BackendOptions& options, WindowSurface window);
  ~VulkanBackend() override;

  const DeviceInfo& device() const override { return info_; }
  using Backend::load;
  void load(const SimConfig& config, const ParticleState& initial, const Tuning& tuning) override;
  BatchTiming step(int k) override;
  // A timestamp before and after every pass (chunks of kProfileChunkSteps steps, one submission
  // each); unavailable on a queue without timestamps.
  PassProfile profile(int k) override;
  ParticleState read_state() override;
  NeighborMode active_neighbor_mode() const override;
  std::vector<ModuleDigest> module_digests() const override;
  std::uint64_t corrupted_guard_bytes() override;

  // Drawing (backend_vulkan/vulkan_renderer.cpp): a graphics pipeline on the compute queue that
  // reads the simulation's buffers as vertex buffers, into an offscreen RGBA8 image.
  bool can_draw() const override;
  BatchTiming frames(int k, const DrawSettings& draw) override;
  void draw(const DrawSettings& draw) override;
  Image read_image() override;

  // The viewer (backend_vulkan/vulkan_window.cpp; needs the WindowSurface constructor): `steps`
  // steps, then one draw of the particles into the next swapchain image, presented. Frames are
  // pipelined (two in flight); DrawSettings' size is ignored: the window's is used.
  PresentTiming present(int steps, const DrawSettings& draw);
  std::string present_mode() const;  // "IMMEDIATE", "MAILBOX", "FIFO" (empty before present)
  // Test-only: the next present() also copies the swapchain image it presents (after the blit,
  // before presentation) to the host; presented_image_for_test() returns it as RGBA, rows top
  // to bottom, once that frame has finished. Needs a surface that allows TRANSFER_SRC.
  void capture_next_present_for_test();
  Image presented_image_for_test();

  // Whether batches are timed by GPU timestamps (the queue's timestampValidBits is non-zero).
  bool has_timestamps() const { return timestamp_valid_bits_ != 0; }
  // Distinct step command buffers recorded since load (tests check that batches reuse them).
  int recorded_step_buffers() const;

  // Test-only planted misuse: sets the particle count the kernels see (the parameter block's n)
  // without changing the buffers, like the paper's missing `i < N` guard; kernels then write past
  // the arrays' ends, into the guard regions.
  void override_kernel_particle_count_for_test(std::uint32_t n);
  // Test-only, before load: behave as if maxComputeWorkGroupCount[0] were `groups`, so that the
  // 2D grid of groups that very large N needs runs at a small N.
  void pretend_max_workgroup_count_for_test(std::uint32_t groups) { info_.limits.max_workgroup_count[0] = groups; }
  // Test-only, before load: behave as if the queue had no timestamps (the wall-clock fallback).
  void pretend_no_timestamps_for_test() { timestamp_valid_bits_ = 0; }
  // Test-only planted misuse: record draws without the compute -> vertex-input barrier and its
  // write-after-read counterpart, so that a test proves synchronization validation sees them.
  void skip_draw_barriers_for_test() { skip_draw_barriers_ = true; }
  // Test-only: the next batch is never submitted, so its fence never signals, and the wait for it
  // gives up after `timeout_s` instead of the hang timeout: the hung-device path, on a healthy one.
  void hang_next_batch_for_test(double timeout_s) { hang_timeout_for_test_ = timeout_s; }

 private:
  struct Loaded;
  struct Graphics;  // vulkan_renderer.hpp
  struct Window;    // vulkan_window.cpp

  struct PassCommands;
  // Records `steps` steps (every pass and its barrier) into `cb`, which is recording.
  void record_steps(VkCommandBuffer cb, int steps) const;
  static void record_pass(VkCommandBuffer cb, const PassCommands& pc);  // the dispatch or fill alone
  void record_barrier(VkCommandBuffer cb, const PassCommands& pc) const;  // the barrier after it
  // Submits `body` as one batch of `k` steps between the timestamps and waits for it.
  BatchTiming run_batch(const std::vector<VkCommandBuffer>& body, int k, const std::string& what);
  // The storage buffer the program calls `name` (kernels::StorageBuffer::name), for drawing.
  VkBuffer storage_buffer(std::string_view name) const;
  std::uint32_t loaded_particles() const;
  std::vector<float> loaded_box_outline() const;  // draw::box_outline_vertices of the loaded box
  Graphics& graphics();         // created on first use
  void forget_draw_commands();  // command buffers that name the previous load's buffers
  // The logical device, its queue, command pool and fence, on the chosen queue family.
  void create_device(bool robust_buffer_access);
  // The window's surface, made right after the instance (vulkan_window.cpp).
  void create_window(WindowSurface window);
  bool can_present(VkPhysicalDevice device, std::uint32_t queue_family) const;

  // One-time submission (upload, readback) that waits for completion.
  template <class Record>
  void submit_and_wait(Record&& record, const char* what, double timeout_s = 0.0);  // 0: the hang timeout
  // Resets the fence and submits `buffers` as one batch that signals it.
  void submit(const std::vector<VkCommandBuffer>& buffers, const std::string& what);
  void wait(VkFence fence, double timeout_s, const std::string& what);
  VkCommandBuffer step_commands(int steps);
  void name(VkObjectType type, std::uint64_t handle, const std::string& name) const;

  BackendOptions options_;
  std::unique_ptr<Instance> instance_;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  DeviceInfo info_;
  VkPhysicalDeviceMemoryProperties memory_{};
  std::uint64_t non_coherent_atom_ = 1;
  std::uint32_t queue_family_ = 0;
  std::uint32_t timestamp_valid_bits_ = 0;
  double timestamp_period_ns_ = 1.0;
  Device device_;
  VkQueue queue_ = VK_NULL_HANDLE;
  CommandPool pool_;
  Fence fence_;
  std::unique_ptr<Loaded> loaded_;
  // Drawing state: after the objects it uses (pool, fence), so destroyed before them.
  bool graphics_queue_ = false;          // the queue family also does graphics
  VkPhysicalDeviceFeatures enabled_features_{};
  VkPhysicalDeviceLimits limits_{};
  bool skip_draw_barriers_ = false;
  std::unique_ptr<Graphics> graphics_;
  std::unique_ptr<Window> window_;
  double hang_timeout_for_test_ = 0.0;  // hang_next_batch_for_test
  double seconds_per_step_ = 0.0;  // from the last batch: sizes the hang timeout of the next
  int loaded_dimension_ = 2;
  bool lost_ = false;              // a batch timed out or the device was lost
  bool robust_buffer_access_ = false;  // the device's robustBufferAccess (vk_robust)
};

}  // namespace sph::vulkan
