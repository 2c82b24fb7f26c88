#pragma once
// The Vulkan compute backend: executes kernels::Program (the SPIR-V modules, buffers and passes
// both GPU backends share) on one Vulkan device, headless.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "backend_vulkan/handles.hpp"
#include "backend_vulkan/instance.hpp"
#include "core/backend.hpp"
#include "kernels/kernels.hpp"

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

class Device;    // device.hpp: the logical device, its queue and the helpers around it
class Renderer;  // vulkan_renderer.hpp
class Window;    // vulkan_window.hpp
struct DrawInputs;
struct MemoryWish;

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

  const DeviceInfo& device() const override;
  using Backend::load;
  void load(const SimConfig& config, const ParticleState& initial, const Tuning& tuning) override;
  BatchTiming step(int k) override;
  // A timestamp before and after every pass (chunks of kProfileChunkSteps steps, one submission
  // each); unavailable on a queue without timestamps.
  PassProfile profile(int k) override;
  ParticleState read_state() override;
  NeighborMode active_neighbor_mode() const override;
  std::uint64_t buffer_bytes() const override;
  std::vector<ModuleDigest> module_digests() const override;
  std::vector<PassPipelineStatistics> pipeline_statistics() const override;
  StageGroups grid_stage_groups() const override { return stage_groups_; }

  // Drawing (the Renderer, vulkan_renderer.*): a graphics pipeline on the compute queue that
  // reads the simulation's buffers as vertex buffers, into an offscreen RGBA8 image.
  bool can_draw() const override;
  BatchTiming frames(int k, const DrawSettings& draw) override;
  void draw(const DrawSettings& draw) override;
  Image read_image() override;

  // The viewer (the Window, vulkan_window.*; needs the WindowSurface constructor): `steps`
  // steps, then one draw of the particles into the next swapchain image, presented. Frames are
  // pipelined (two in flight); DrawSettings' size is ignored: the window's is used.
  PresentTiming present(int steps, const DrawSettings& draw);
  std::string present_mode() const;  // "IMMEDIATE", "MAILBOX", "FIFO" (empty before present)

  // Whether batches are timed by GPU timestamps (the queue's timestampValidBits is non-zero).
  bool has_timestamps() const;
  // Distinct step command buffers recorded since load (tests check that batches reuse them).
  int recorded_step_buffers() const;

 private:
  // Planted faults, guard regions and pretended limits for the tests (tests/vulkan_test_peer.hpp).
  friend class VulkanBackendTestPeer;

  StageGroups stage_groups_;  // from the last read_state

  struct Loaded;
  struct PassCommands;

  // The phases of load(), in order, each filling in its part of `L`.
  void create_buffers(Loaded& L, const MemoryWish& particle_memory);  // storage (+ guards), params, readback
  void create_descriptors(Loaded& L);  // the one descriptor set and the pipeline layout
  // modules (in the `spirv` tuning's form), one pipeline per pass, barriers
  // statistics: made with VK_PIPELINE_CREATE_CAPTURE_STATISTICS_BIT_KHR, their statistics kept.
  void create_pipelines(Loaded& L, bool global_barrier, kernels::SpirvForm form, bool statistics);
  void upload(Loaded& L, const ParticleState& initial);  // the initial state, guards and parameter block
  void record_readback(Loaded& L);   // state buffers and guard regions into host memory, recorded once
  void create_timestamps(Loaded& L);  // the query pool and the command buffers around each batch

  // Records `steps` steps (every pass and its barrier) into `cb`, which is recording.
  void record_steps(VkCommandBuffer cb, int steps) const;
  static void record_pass(VkCommandBuffer cb, const PassCommands& pc);  // the dispatch or fill alone
  void record_barrier(VkCommandBuffer cb, const PassCommands& pc) const;  // the barrier after it
  // Submits `body` as one batch of `k` steps between the timestamps and waits for it.
  BatchTiming run_batch(const std::vector<VkCommandBuffer>& body, int k, const std::string& what);
  VkCommandBuffer step_commands(int steps);
  void check_usable(const char* call) const;  // loaded and not lost
  // The storage buffer the program calls `name` (kernels::StorageBuffer::name), for drawing.
  VkBuffer storage_buffer(std::string_view name) const;
  VkBuffer parameter_block() const;  // the uniform buffer of kernels::Params
  // Guard bytes (kernels::fill_guard) after the buffers' ends that changed since the load wrote
  // them (0 without guard regions).
  std::uint64_t corrupted_guard_bytes();
  DrawInputs draw_inputs(const DrawSettings& settings) const;  // what the renderer reads
  Renderer& renderer();         // created on first use
  void forget_draw_commands();  // command buffers that name the previous load's buffers

  std::unique_ptr<Instance> instance_;
  std::unique_ptr<Device> device_;  // after the instance, before everything made from it
  std::unique_ptr<Loaded> loaded_;
  // Compute pipelines kept across loads: a pass whose module words, specialization constants and
  // buffer bindings are an earlier load's reuses that load's pipeline (its layout is identically
  // defined, so compatible). The driver's compile is most of a small load's time, and tests and
  // sweeps load the same kernels many times over. Emptied when the device is made again, and
  // when it holds kMaxCachedPipelines.
  struct PipelineKey {
    std::vector<std::uint32_t> words;     // the module's, compared whole (no hash can collide)
    std::vector<std::uint32_t> spec;      // (id, value) pairs
    std::vector<std::uint32_t> bindings;  // the storage buffers' bindings (the set layout)
    bool statistics = false;
    auto operator<=>(const PipelineKey&) const = default;
  };
  static constexpr std::size_t kMaxCachedPipelines = 512;
  std::map<PipelineKey, Pipeline> pipelines_;
  // Drawing state: after the objects it uses, so destroyed before them. The window is made
  // before the device (its surface decides the queue) but belongs to it: destroyed first.
  // Set by the tests only (tests/vulkan_test_peer.hpp), before a load: guard regions of this
  // many bytes after every storage buffer; planted misuses: no barriers after the passes and
  // draws, or after the draws only.
  std::uint32_t guard_bytes_ = 0;
  bool skip_barriers_ = false;
  bool skip_draw_barriers_ = false;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<Window> window_;
  double seconds_per_step_ = 0.0;  // from the last batch: sizes the hang timeout of the next
  int loaded_dimension_ = 2;
};

}  // namespace sph::vulkan
