#pragma once
// The Vulkan device layer: the logical device on one queue of the chosen physical device, its
// command pool and fence, and the one copy of each helper the compute backend, the renderer and
// the viewer's window allocate, record and submit through (memory-type choice, buffers, barriers,
// command buffers, submission and waiting, debug names).
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <vulkan/vulkan.h>

#include "backend_vulkan/handles.hpp"
#include "backend_vulkan/instance.hpp"
#include "core/backend.hpp"

namespace sph::vulkan {

// What a memory type must have (`required`), should have (each `preferred` flag counts twice)
// and had better not have (each `avoided` flag counts once against it). `purpose` names it in
// errors.
struct MemoryWish {
  VkMemoryPropertyFlags required = 0;
  VkMemoryPropertyFlags preferred = 0;
  VkMemoryPropertyFlags avoided = 0;
  const char* purpose = "";
};
// Particle data and images live in device memory: on the H100 a storage buffer in HOST_VISIBLE
// (system) memory made a kernel about 13x slower. Avoiding HOST_VISIBLE keeps it off the BAR
// window too.
inline constexpr MemoryWish kDeviceMemory{VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, 0, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT,
                                          "device-local"};
// Memory the host writes (staging, uniform blocks, vertices).
inline constexpr MemoryWish kUploadMemory{VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT, VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, 0,
                                          "host-visible upload"};
// Memory the host reads: cached makes the host's reads fast.
inline constexpr MemoryWish kReadbackMemory{VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT,
                                            VK_MEMORY_PROPERTY_HOST_CACHED_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, 0,
                                            "host-visible readback"};

// The best-scoring memory type among `allowed` (a memoryTypeBits mask) for `wish`; the lowest
// index breaks ties. Throws Unsupported when no allowed type has the required flags.
std::uint32_t find_memory_type(const VkPhysicalDeviceMemoryProperties& memory, std::uint32_t allowed,
                               const MemoryWish& wish);

// A buffer with its own allocation (a handful per load: no sub-allocator needed).
struct AllocatedBuffer {
  Buffer buffer;
  Memory memory;
  VkDeviceSize size = 0;
  std::byte* mapped = nullptr;  // host-visible buffers stay mapped for their lifetime
  bool coherent = true;
};

// A barrier over the whole of `buffer`, on one queue family.
VkBufferMemoryBarrier buffer_barrier(VkBuffer buffer, VkAccessFlags src, VkAccessFlags dst);

// vkBeginCommandBuffer / vkEndCommandBuffer, checked.
void begin_commands(VkCommandBuffer cb, VkCommandBufferUsageFlags flags, std::string_view what = {});
void end_commands(VkCommandBuffer cb, std::string_view what = {});

// A fault planted in a device's submissions: the one seam tests use to make a healthy device look
// hung (tests/vulkan_test_peer.hpp installs one; nothing in the backend does).
class SubmissionFault {
 public:
  virtual ~SubmissionFault() = default;
  // Asked before every submission: true drops it (the fence is reset and nothing signals it).
  virtual bool drop_submission() = 0;
  // The timeout of every wait, given the one its caller asked for.
  virtual double wait_timeout(double requested_s) = 0;
};

class Device {
 public:
  // Chooses the queue family of `chosen` and creates the logical device, its queue, command pool
  // and fence. The family computes; among several, one that can time (timestampValidBits) and one
  // that also does graphics, so that frames draw on the same queue as the steps (no queue
  // ownership transfers). With a `surface` (the viewer's), the family must draw and present to
  // it, and the device gets VK_KHR_swapchain. Throws Unsupported when no family qualifies.
  Device(const Instance& instance, const PhysicalDevice& chosen, VkSurfaceKHR surface = VK_NULL_HANDLE);
  // The owner idles the device before destroying what it made from it; a device whose work
  // never finished is not destroyed at all: the owner leaks this object (see ~VulkanBackend).
  ~Device() = default;
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  // Makes the logical device, pool and fence again with or without robustBufferAccess (a device
  // feature). Everything made from the previous device must be gone; the queue choice stays.
  void recreate(bool robust_buffer_access);

  VkDevice get() const { return device_.get(); }
  VkPhysicalDevice physical() const { return physical_; }
  const DeviceInfo& info() const { return info_; }
  VkQueue queue() const { return queue_; }
  std::uint32_t queue_family() const { return queue_family_; }
  VkCommandPool pool() const { return pool_.get(); }
  VkFence fence() const { return fence_.get(); }
  bool graphics_queue() const { return graphics_queue_; }  // the queue family also does graphics
  bool presents() const { return presents_; }              // made for a surface
  const VkPhysicalDeviceFeatures& features() const { return enabled_features_; }
  const VkPhysicalDeviceLimits& limits() const { return limits_; }
  const VkPhysicalDeviceMemoryProperties& memory() const { return memory_; }
  bool robust_buffer_access() const { return robust_buffer_access_; }
  // VK_KHR_pipeline_executable_properties, enabled where the device has it (pipelines made with
  // VK_PIPELINE_CREATE_CAPTURE_STATISTICS_BIT_KHR then report the driver's statistics).
  bool pipeline_statistics() const { return pipeline_statistics_ != nullptr; }
  // The statistics of each executable of a pipeline made with that flag ("executable: name"
  // when it has several), as numbers (booleans 0 / 1); empty without the extension.
  std::vector<std::pair<std::string, double>> pipeline_statistics(VkPipeline pipeline) const;

  // Timestamps on the queue: valid bits (0: none) and the seconds between two of them, modulo
  // the valid bits (survives a wrap-around).
  std::uint32_t timestamp_valid_bits() const { return timestamp_valid_bits_; }
  double timestamp_seconds(std::uint64_t from, std::uint64_t to) const;

  // A batch timed out or the device was lost: nothing may be submitted or destroyed any more.
  bool lost() const { return lost_; }
  void mark_lost() { lost_ = true; }

  // Names an object for validation messages (no-op unless validating).
  void name(VkObjectType type, std::uint64_t handle, const std::string& what) const;
  template <class Handle>
  void name(VkObjectType type, Handle* handle, const std::string& what) const {
    name(type, reinterpret_cast<std::uint64_t>(handle), what);
  }

  // Memory of a type chosen for `wish` among those `req` allows.
  Memory allocate_memory(const VkMemoryRequirements& req, const MemoryWish& wish, const std::string& what) const;
  // A buffer with its own memory, bound; mapped for its lifetime when the wish requires
  // HOST_VISIBLE. `what` names it in errors ("the <what> buffer").
  AllocatedBuffer create_buffer(VkDeviceSize size, VkBufferUsageFlags usage, const MemoryWish& wish,
                                const std::string& what) const;
  // Host writes to / device writes from a mapped buffer become visible (no-ops when coherent).
  void flush(const AllocatedBuffer& buffer, const std::string& what) const;
  void invalidate(const AllocatedBuffer& buffer, const std::string& what) const;

  // A shader module from SPIR-V words, byte for byte.
  ShaderModule create_shader_module(std::span<const std::uint32_t> words, const std::string& what) const;
  CommandPool create_command_pool(VkCommandPoolCreateFlags flags, const std::string& what) const;
  // A primary command buffer from `pool` (VK_NULL_HANDLE: the device's own pool).
  CommandBuffer allocate_commands(VkCommandPool pool = VK_NULL_HANDLE, const std::string& what = {}) const;
  Fence create_fence(const std::string& what) const;
  Semaphore create_semaphore(const std::string& what) const;

  // Resets the device's fence and submits `buffers` as one batch that signals it.
  void submit(const std::vector<VkCommandBuffer>& buffers, const std::string& what);
  // Waits for `fence`; after `timeout_s` the device is declared hung (lost) and Error thrown.
  void wait(VkFence fence, double timeout_s, const std::string& what);
  // One-time commands (upload, readback, a single draw) recorded by `record`, submitted and
  // waited for.
  void submit_and_wait(const std::function<void(VkCommandBuffer)>& record, const std::string& what,
                       double timeout_s);

 private:
  // tests/vulkan_test_peer.hpp: pretends smaller limits or no timestamps, plants a fault.
  friend class VulkanBackendTestPeer;

  void create(bool robust_buffer_access);

  const Instance& instance_;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  DeviceInfo info_;
  VkPhysicalDeviceMemoryProperties memory_{};
  VkPhysicalDeviceLimits limits_{};
  std::uint32_t queue_family_ = 0;
  bool graphics_queue_ = false;
  bool presents_ = false;
  std::uint32_t timestamp_valid_bits_ = 0;
  double timestamp_period_ns_ = 1.0;
  VkPhysicalDeviceFeatures enabled_features_{};
  bool robust_buffer_access_ = false;
  PFN_vkGetPipelineExecutablePropertiesKHR pipeline_executables_ = nullptr;  // both or neither
  PFN_vkGetPipelineExecutableStatisticsKHR pipeline_statistics_ = nullptr;
  bool lost_ = false;
  // The device first: destroyed after its pool and fence.
  LogicalDevice device_;
  VkQueue queue_ = VK_NULL_HANDLE;
  CommandPool pool_;
  Fence fence_;
  std::unique_ptr<SubmissionFault> fault_;  // none outside the tests
};

}  // namespace sph::vulkan
