#pragma once
// The Vulkan compute backend: executes kernels::Program (the SPIR-V modules, buffers and passes
// both GPU backends share) on one Vulkan device, headless.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "backend_vulkan/handles.hpp"
#include "backend_vulkan/instance.hpp"
#include "core/backend.hpp"
#include "shaders/kernels.hpp"

namespace sph::vulkan {

// Steps recorded into one command buffer at most. A batch of k steps re-submits a cached buffer
// of this many steps k / kMaxStepsPerCommandBuffer times plus one buffer for the remainder, so
// the recording cost is paid once per distinct batch size, not per step.
inline constexpr int kMaxStepsPerCommandBuffer = 256;

// The 32-bit word repeated in guard regions (BackendOptions::guard_bytes): a NaN pattern no kernel
// result reproduces, so any write into a guard changes at least one byte.
inline constexpr std::uint32_t kGuardPattern = 0x7fa5a5a5u;

class VulkanBackend final : public Backend {
 public:
  // Creates the instance (validation per options), picks the device and creates the compute
  // queue. Throws Unsupported("no Vulkan device ...") when there is none, InvalidInput when the
  // device selector matches nothing.
  explicit VulkanBackend(const BackendOptions& options);
  ~VulkanBackend() override;

  const DeviceInfo& device() const override { return info_; }
  void load(const SimConfig& config, const ParticleState& initial) override;
  BatchTiming step(int k) override;
  ParticleState read_state() override;
  NeighborMode active_neighbor_mode() const override;
  std::vector<ModuleDigest> module_digests() const override;
  std::uint64_t corrupted_guard_bytes() override;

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

 private:
  struct Loaded;

  // One-time submission (upload, readback) that waits for completion.
  template <class Record>
  void submit_and_wait(Record&& record, const char* what);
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
  double seconds_per_step_ = 0.0;  // from the last batch: sizes the hang timeout of the next
  bool lost_ = false;              // a batch timed out or the device was lost
};

}  // namespace sph::vulkan
