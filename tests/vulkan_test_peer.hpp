#pragma once
// The tests' access to the Vulkan backend's insides (a friend of VulkanBackend and Device): planted
// misuses, guard regions, pretended limits and a planted hang, none of which the production
// classes offer.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>

#include <vulkan/vulkan.h>

#include "backend_vulkan/device.hpp"
#include "backend_vulkan/vulkan_backend.hpp"
#include "backend_vulkan/vulkan_window.hpp"
#include "core/error.hpp"
#include "kernels/kernels.hpp"

namespace sph::vulkan {

class VulkanBackendTestPeer {
 public:
  explicit VulkanBackendTestPeer(VulkanBackend& backend) : backend_(backend) {}

  // The compute pipelines kept across loads (VulkanBackend::pipelines_).
  std::size_t kept_pipelines() const { return backend_.pipelines_.size(); }

  // A planted misuse: sets the particle count the kernels see (the parameter block's n) without
  // changing the buffers, like the paper's missing `i < N` guard; kernels then write past the
  // arrays' ends, into the guard regions.
  void override_kernel_particle_count(std::uint32_t n) {
    const VkBuffer params = backend_.parameter_block();
    backend_.device_->submit_and_wait(
        [&](VkCommandBuffer cb) {
          // Earlier dispatches read the block: they finish before it is overwritten.
          vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr,
                               0, nullptr, 0, nullptr);
          vkCmdUpdateBuffer(cb, params, offsetof(kernels::Params, n), sizeof(n), &n);
          const VkBufferMemoryBarrier after =
              buffer_barrier(params, VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_UNIFORM_READ_BIT);
          vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 0, nullptr,
                               1, &after, 0, nullptr);
        },
        "overriding the kernels' particle count", 60.0);
  }
  // Before load: behave as if maxComputeWorkGroupCount[0] were `groups`, so that the 2D grid of
  // groups that very large N needs runs at a small N.
  void pretend_max_workgroup_count(std::uint32_t groups) {
    backend_.device_->info_.limits.max_workgroup_count[0] = groups;
  }
  // Before load: behave as if the queue had no timestamps (the wall-clock fallback).
  void pretend_no_timestamps() { backend_.device_->timestamp_valid_bits_ = 0; }
  // Before load: guard regions of `bytes` (rounded up to whole words) after every storage buffer,
  // bound with it and filled with kernels::kGuardWord; corrupted_guard_bytes() counts the bytes
  // of them that changed since.
  void plant_guards(std::uint32_t bytes) { backend_.guard_bytes_ = bytes; }
  std::uint64_t corrupted_guard_bytes() { return backend_.corrupted_guard_bytes(); }
  // A planted misuse: no barriers after the passes (nor the draws), so that a test proves
  // synchronization validation sees the hazards.
  void skip_barriers() { backend_.skip_barriers_ = true; }
  // A planted misuse: record draws without the compute -> vertex-input barrier and its
  // write-after-read counterpart, so that a test proves synchronization validation sees them.
  void skip_draw_barriers() { backend_.skip_draw_barriers_ = true; }
  // The next batch is never submitted, so its fence never signals, and the wait for it gives up
  // after `timeout_s` instead of the hang timeout: the hung-device path, on a healthy device.
  void hang_next_batch(double timeout_s) { backend_.device_->fault_ = std::make_unique<HangNextBatch>(timeout_s); }
  // The next present() also copies the swapchain image it presents to the host; presented_image()
  // returns it as RGBA once that frame has finished. Needs a surface that allows TRANSFER_SRC.
  void capture_next_present() {
    if (!backend_.window_) throw Error("vulkan backend: capture needs a backend made with a WindowSurface");
    backend_.window_->request_capture();
  }
  Image presented_image() {
    if (!backend_.window_) throw Error("vulkan backend: no presented frame was captured");
    return backend_.window_->captured_image(*backend_.device_);
  }

 private:
  class HangNextBatch final : public SubmissionFault {
   public:
    explicit HangNextBatch(double timeout_s) : timeout_s_(timeout_s) {}
    bool drop_submission() override { return std::exchange(armed_, false) ? (dropped_ = true) : false; }
    double wait_timeout(double requested_s) override {
      return std::exchange(dropped_, false) ? timeout_s_ : requested_s;
    }

   private:
    double timeout_s_;
    bool armed_ = true;
    bool dropped_ = false;
  };

  VulkanBackend& backend_;
};

}  // namespace sph::vulkan
