#include "backend_vulkan/vulkan_backend.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cstddef>
#include <cstring>
#include <iostream>
#include <optional>
#include <string>

#include "backend_vulkan/check.hpp"
#include "backend_vulkan/vulkan_renderer.hpp"
#include "backend_vulkan/vulkan_window.hpp"
#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::vulkan {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A batch that shows no sign of finishing after this long (plus ten times its expected duration)
// is declared hung: a clear error instead of a process that never returns.
constexpr double kHangTimeoutSeconds = 60.0;
// Before any batch of a load was measured, its duration is estimated from the pair interactions
// it evaluates at the rate of a slow software driver, so large first batches on lavapipe are not
// mistaken for hangs.
constexpr double kPessimisticPairsPerSecond = 1e8;

// VERTEX_BUFFER: the renderer draws the particles straight from these buffers.
constexpr VkBufferUsageFlags kStorageUsage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
                                             VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_VERTEX_BUFFER_BIT;

struct MemoryWish {
  VkMemoryPropertyFlags required = 0;
  VkMemoryPropertyFlags preferred = 0;
  VkMemoryPropertyFlags avoided = 0;
  const char* purpose = "";
};
// Particle data lives in device memory: on the H100 a storage buffer in HOST_VISIBLE (system)
// memory made a kernel about 13x slower. Avoiding HOST_VISIBLE keeps it off the BAR window too.
constexpr MemoryWish kDeviceMemory{VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, 0, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT,
                                   "device-local"};
constexpr MemoryWish kUploadMemory{VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT, VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, 0,
                                   "host-visible upload"};
// Cached memory makes the host's reads of a readback fast.
constexpr MemoryWish kReadbackMemory{VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT,
                                     VK_MEMORY_PROPERTY_HOST_CACHED_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, 0,
                                     "host-visible readback"};

std::uint32_t find_memory_type(const VkPhysicalDeviceMemoryProperties& m, std::uint32_t allowed,
                               const MemoryWish& wish) {
  int best_score = -1000;
  std::uint32_t best = UINT32_MAX;
  for (std::uint32_t t = 0; t < m.memoryTypeCount; ++t) {
    const VkMemoryPropertyFlags f = m.memoryTypes[t].propertyFlags;
    if (!(allowed & (1u << t)) || (f & wish.required) != wish.required) continue;
    const int score = 2 * std::popcount(f & wish.preferred) - std::popcount(f & wish.avoided);
    if (score > best_score) best_score = score, best = t;
  }
  if (best == UINT32_MAX)
    throw Unsupported(cat("this Vulkan device offers no ", wish.purpose, " memory type for a buffer"));
  return best;
}

std::uint32_t words_of(std::uint32_t bytes) { return (bytes + 3u) & ~3u; }

}  // namespace

// A buffer with its own allocation (a handful per load: no sub-allocator needed).
struct AllocatedBuffer {
  Buffer buffer;
  Memory memory;
  VkDeviceSize size = 0;
  std::byte* mapped = nullptr;  // host-visible buffers stay mapped for their lifetime
  bool coherent = true;
};

namespace {

struct BufferFactory {
  VkDevice device;
  const VkPhysicalDeviceMemoryProperties& memory;

  AllocatedBuffer create(VkDeviceSize size, VkBufferUsageFlags usage, const MemoryWish& wish,
                         const std::string& what) const {
    AllocatedBuffer b;
    b.size = size;
    VkBufferCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
    info.size = size;
    info.usage = usage;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    VkBuffer raw = VK_NULL_HANDLE;
    check(vkCreateBuffer(device, &info, nullptr, &raw), "vkCreateBuffer", cat("creating the ", what, " buffer"));
    b.buffer = Buffer(device, raw);

    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(device, raw, &req);
    const std::uint32_t type = find_memory_type(memory, req.memoryTypeBits, wish);
    VkMemoryAllocateInfo alloc{};
    alloc.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
    alloc.allocationSize = req.size;
    alloc.memoryTypeIndex = type;
    VkDeviceMemory mem = VK_NULL_HANDLE;
    check(vkAllocateMemory(device, &alloc, nullptr, &mem), "vkAllocateMemory",
          cat("allocating ", req.size, " bytes of ", wish.purpose, " memory for the ", what, " buffer"));
    b.memory = Memory(device, mem);
    check(vkBindBufferMemory(device, raw, mem, 0), "vkBindBufferMemory", what);

    const VkMemoryPropertyFlags flags = memory.memoryTypes[type].propertyFlags;
    b.coherent = (flags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT) != 0;
    if (wish.required & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) {
      void* p = nullptr;
      check(vkMapMemory(device, mem, 0, VK_WHOLE_SIZE, 0, &p), "vkMapMemory", what);
      b.mapped = static_cast<std::byte*>(p);
    }
    return b;
  }
};

VkBufferMemoryBarrier buffer_barrier(VkBuffer buffer, VkAccessFlags src, VkAccessFlags dst) {
  VkBufferMemoryBarrier b{};
  b.sType = VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER;
  b.srcAccessMask = src;
  b.dstAccessMask = dst;
  b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.buffer = buffer;
  b.offset = 0;
  b.size = VK_WHOLE_SIZE;
  return b;
}

}  // namespace

// What recording one pass needs, worked out once per load.
struct VulkanBackend::PassCommands {
  const kernels::Pass* pass = nullptr;
  std::string name;                      // kernels::pass_name (profiles)
  VkPipeline pipeline = VK_NULL_HANDLE;  // dispatch passes
  kernels::DispatchSize groups;
  VkBuffer fill_buffer = VK_NULL_HANDLE;  // fill_zero passes
  VkDeviceSize fill_bytes = 0;
  VkPipelineStageFlags src_stage = 0, dst_stage = 0;
  std::vector<VkBufferMemoryBarrier> barriers;  // one per buffer the pass writes
  std::optional<VkMemoryBarrier> global;        // vk_barrier=global: one memory barrier instead
};

struct VulkanBackend::Loaded {
  explicit Loaded(kernels::Program p) : program(std::move(p)) {}

  struct Storage {
    const kernels::StorageBuffer* spec = nullptr;  // in program.buffers()
    VkDeviceSize data_bytes = 0;
    VkDeviceSize guard_bytes = 0;
    AllocatedBuffer gpu;
    VkDeviceSize readback_data = 0;   // offsets in the readback buffer
    VkDeviceSize readback_guard = 0;
  };

  kernels::Program program;
  std::vector<Storage> storage;
  AllocatedBuffer params;
  AllocatedBuffer readback;
  DescriptorSetLayout set_layout;
  DescriptorPool descriptor_pool;
  VkDescriptorSet set = VK_NULL_HANDLE;  // freed with its pool
  PipelineLayout pipeline_layout;
  std::vector<std::pair<kernels::Kernel, ShaderModule>> modules;
  std::vector<ModuleDigest> digests;
  std::vector<Pipeline> pipelines;
  std::vector<PassCommands> passes;
  int steps_per_command_buffer = kMaxStepsPerCommandBuffer;  // vk_steps_per_cb
  QueryPool profile_queries;                                  // created by the first profile()
  std::uint32_t profile_query_count = 0;
  double pairs_per_step = 0.0;  // neighbour candidates evaluated per step (kernels::Pass::candidates)
  QueryPool timestamps;
  CommandBuffer timing_begin, timing_end;
  CommandBuffer readback_commands;
  std::vector<std::pair<int, CommandBuffer>> step_buffers;  // by step count, most recently used last
  int recorded_step_buffers = 0;
};

VulkanBackend::VulkanBackend(const BackendOptions& options, WindowSurface window) : options_(options) {
  instance_ = std::make_unique<Instance>(options.validate, window.instance_extensions);
  if (window.create_surface) create_window(std::move(window));
  const std::vector<PhysicalDevice> devices = instance_->devices();
  const PhysicalDevice& chosen = devices[select_device(devices, options.device_selector)];
  physical_ = chosen.handle;
  info_ = chosen.info;
  vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(physical_, &props);
  non_coherent_atom_ = std::max<VkDeviceSize>(1, props.limits.nonCoherentAtomSize);
  limits_ = props.limits;
  timestamp_period_ns_ = props.limits.timestampPeriod;

  // A compute queue; among several, one that can time (timestampValidBits) and one that also
  // does graphics, so that frames draw on the same queue as the steps (no queue ownership
  // transfers). The viewer's queue must do graphics and present to its window.
  std::uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &count, families.data());
  int best_score = -1;
  for (std::uint32_t f = 0; f < count; ++f) {
    if (!(families[f].queueFlags & VK_QUEUE_COMPUTE_BIT) || families[f].queueCount == 0) continue;
    if (window_ && (!(families[f].queueFlags & VK_QUEUE_GRAPHICS_BIT) || !can_present(physical_, f))) continue;
    const int score = (families[f].timestampValidBits ? 2 : 0) + ((families[f].queueFlags & VK_QUEUE_GRAPHICS_BIT) ? 1 : 0);
    if (score > best_score) best_score = score, queue_family_ = f;
  }
  if (best_score < 0)
    throw Unsupported(cat("the Vulkan device ", info_.device, " has no compute queue",
                          window_ ? " that also draws and presents to this window" : ""));
  graphics_queue_ = (families[queue_family_].queueFlags & VK_QUEUE_GRAPHICS_BIT) != 0;
  timestamp_valid_bits_ = timestamp_period_ns_ > 0.0 ? families[queue_family_].timestampValidBits : 0;

  create_device(false);
}

void VulkanBackend::create_device(bool robust_buffer_access) {
  std::uint32_t ext_count = 0;
  check(vkEnumerateDeviceExtensionProperties(physical_, nullptr, &ext_count, nullptr), "vkEnumerateDeviceExtensionProperties");
  std::vector<VkExtensionProperties> available(ext_count);
  check(vkEnumerateDeviceExtensionProperties(physical_, nullptr, &ext_count, available.data()),
        "vkEnumerateDeviceExtensionProperties");
  std::vector<const char*> extensions;
  // A portability implementation must have its subset extension enabled (the spec requires it).
  for (std::uint32_t e = 0; e < ext_count; ++e)
    if (std::strcmp(available[e].extensionName, "VK_KHR_portability_subset") == 0)
      extensions.push_back("VK_KHR_portability_subset");
  if (window_) extensions.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  // The paper's 5-pixel points need largePoints (without it every point is one pixel wide).
  VkPhysicalDeviceFeatures supported{};
  vkGetPhysicalDeviceFeatures(physical_, &supported);
  enabled_features_.largePoints = supported.largePoints;
  if (robust_buffer_access && !supported.robustBufferAccess)
    throw Unsupported(cat("the Vulkan device ", info_.device, " has no robustBufferAccess (vk_robust=on)"));
  enabled_features_.robustBufferAccess = robust_buffer_access ? VK_TRUE : VK_FALSE;
  robust_buffer_access_ = robust_buffer_access;
  const float priority = 1.0f;
  VkDeviceQueueCreateInfo queue_info{};
  queue_info.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
  queue_info.queueFamilyIndex = queue_family_;
  queue_info.queueCount = 1;
  queue_info.pQueuePriorities = &priority;
  VkDeviceCreateInfo device_info{};
  device_info.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
  device_info.queueCreateInfoCount = 1;
  device_info.pQueueCreateInfos = &queue_info;
  device_info.enabledExtensionCount = static_cast<std::uint32_t>(extensions.size());
  device_info.ppEnabledExtensionNames = extensions.data();
  device_info.pEnabledFeatures = &enabled_features_;
  VkDevice device = VK_NULL_HANDLE;
  check(vkCreateDevice(physical_, &device_info, nullptr, &device), "vkCreateDevice", info_.device);
  device_ = Device(device);
  vkGetDeviceQueue(device, queue_family_, 0, &queue_);

  VkCommandPoolCreateInfo pool_info{};
  pool_info.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
  pool_info.queueFamilyIndex = queue_family_;
  VkCommandPool pool = VK_NULL_HANDLE;
  check(vkCreateCommandPool(device, &pool_info, nullptr, &pool), "vkCreateCommandPool");
  pool_ = CommandPool(device, pool);

  VkFenceCreateInfo fence_info{};
  fence_info.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
  VkFence fence = VK_NULL_HANDLE;
  check(vkCreateFence(device, &fence_info, nullptr, &fence), "vkCreateFence");
  fence_ = Fence(device, fence);
}

VulkanBackend::~VulkanBackend() {
  if (lost_ && device_.get() != VK_NULL_HANDLE) {
    // A batch never finished or the device was lost: destroying objects the device may still be
    // using is undefined behaviour (and vkDeviceWaitIdle could block forever), so they are
    // deliberately leaked; the process is expected to report the error and exit.
    (void)window_.release();
    (void)graphics_.release();
    (void)loaded_.release();
    (void)fence_.release();
    (void)pool_.release();
    (void)device_.release();
    (void)instance_.release();
    return;
  }
  if (device_.get() != VK_NULL_HANDLE) {
    const VkResult r = vkDeviceWaitIdle(device_.get());
    if (r != VK_SUCCESS && r != VK_ERROR_DEVICE_LOST)  // a lost device was reported when it happened
      std::cerr << "vulkan backend: vkDeviceWaitIdle failed with " << result_name(r) << " on shutdown\n";
  }
}

void VulkanBackend::name(VkObjectType type, std::uint64_t handle, const std::string& what) const {
  if (instance_->validating()) instance_->name_object(device_.get(), type, handle, what);
}

void VulkanBackend::submit(const std::vector<VkCommandBuffer>& buffers, const std::string& what) {
  VkSubmitInfo info{};
  info.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  info.commandBufferCount = static_cast<std::uint32_t>(buffers.size());
  info.pCommandBuffers = buffers.data();
  VkFence fence = fence_.get();
  check(vkResetFences(device_.get(), 1, &fence), "vkResetFences", what);
  const VkResult r = vkQueueSubmit(queue_, 1, &info, fence);
  if (r == VK_ERROR_DEVICE_LOST) lost_ = true;
  check(r, "vkQueueSubmit", what);
}

void VulkanBackend::wait(VkFence fence, double timeout_s, const std::string& what) {
  const auto ns = static_cast<std::uint64_t>(std::min(timeout_s, 1e7) * 1e9);
  const VkResult r = vkWaitForFences(device_.get(), 1, &fence, VK_TRUE, ns);
  if (r == VK_TIMEOUT) {
    lost_ = true;
    throw Error(cat("vulkan backend: ", what, " did not finish within ", timeout_s,
                    " s (vkWaitForFences returned VK_TIMEOUT); the device looks hung and this backend cannot be used "
                    "any more"));
  }
  if (r == VK_ERROR_DEVICE_LOST) lost_ = true;
  check(r, "vkWaitForFences", what);
}

namespace {

void begin(VkCommandBuffer cb, VkCommandBufferUsageFlags flags) {
  VkCommandBufferBeginInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  info.flags = flags;
  check(vkBeginCommandBuffer(cb, &info), "vkBeginCommandBuffer");
}

CommandBuffer allocate(VkDevice device, VkCommandPool pool) {
  VkCommandBufferAllocateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
  info.commandPool = pool;
  info.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  info.commandBufferCount = 1;
  VkCommandBuffer cb = VK_NULL_HANDLE;
  check(vkAllocateCommandBuffers(device, &info, &cb), "vkAllocateCommandBuffers");
  return CommandBuffer(device, pool, cb);
}

}  // namespace

template <class Record>
void VulkanBackend::submit_and_wait(Record&& record, const char* what, double timeout_s) {
  CommandBuffer cb = allocate(device_.get(), pool_.get());
  begin(cb.get(), VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT);
  record(cb.get());
  check(vkEndCommandBuffer(cb.get()), "vkEndCommandBuffer", what);
  submit({cb.get()}, what);
  wait(fence_.get(), timeout_s > 0.0 ? timeout_s : kHangTimeoutSeconds, what);
}

const std::vector<TuningKey>& vulkan_tuning_keys() {
  static const std::vector<TuningKey> keys = {
      {"vk_barrier",
       "the barrier after each pass: a VkBufferMemoryBarrier per buffer the pass wrote, or one global VkMemoryBarrier",
       {"buffer", "global"}},
      {"vk_memory",
       "memory of the particle buffers: DEVICE_LOCAL and not host-visible, DEVICE_LOCAL and HOST_VISIBLE (the "
       "BAR / resizable-BAR heap), or host memory (HOST_VISIBLE, not DEVICE_LOCAL where the device has such a type)",
       {"device", "device_host_visible", "host"}},
      {"vk_steps_per_cb", "steps recorded into one command buffer (a batch re-submits it)", {}, 1, 4096,
       kMaxStepsPerCommandBuffer},
      {"vk_robust",
       "robustBufferAccess: off (the default: kernels guard their own indices) or on, the device made again with "
       "bounds-checked buffer access for every pipeline",
       {"off", "on"}},
  };
  return keys;
}

void VulkanBackend::load(const SimConfig& config, const ParticleState& initial, const Tuning& tuning) {
  if (lost_) throw Error("vulkan backend: the device was lost or hung; create a new backend");
  const auto& keys = vulkan_tuning_keys();
  check_tuning("vulkan", keys, tuning);
  const std::string memory_choice = tuning_value(keys, tuning, "vk_memory");
  const MemoryWish particle_memory =
      memory_choice == "device_host_visible"
          ? MemoryWish{VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT, 0, 0,
                       "device-local host-visible"}
      : memory_choice == "host"
          ? MemoryWish{VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT, VK_MEMORY_PROPERTY_HOST_COHERENT_BIT,
                       VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, "host-visible"}
          : kDeviceMemory;
  const bool global_barrier = tuning_value(keys, tuning, "vk_barrier") == "global";
  if (loaded_) {
    check(vkDeviceWaitIdle(device_.get()), "vkDeviceWaitIdle", "releasing the previous load");
    forget_draw_commands();
    loaded_.reset();
  }
  if (const bool robust = tuning_value(keys, tuning, "vk_robust") == "on"; robust != robust_buffer_access_) {
    // robustBufferAccess is a device feature: the device (and what was made from it) is made again.
    if (window_) throw InvalidInput("vk_robust cannot change the device of a window's backend");
    check(vkDeviceWaitIdle(device_.get()), "vkDeviceWaitIdle", "making the device again (vk_robust)");
    graphics_.reset();
    fence_ = Fence();
    pool_ = CommandPool();
    device_ = Device();
    create_device(robust);
  }
  seconds_per_step_ = 0.0;
  loaded_dimension_ = config->dimension;
  const SimParams& p = config.params();
  if (static_cast<std::int64_t>(initial.size()) != p.particles)
    throw InvalidInput(cat("the initial state has ", initial.size(), " particles but the configuration ",
                           p.particles));

  // Checks the work-group size, buffer sizes and memory against this device's limits.
  auto L = std::make_unique<Loaded>(kernels::Program(config, info_));
  L->steps_per_command_buffer = static_cast<int>(tuning_number(keys, tuning, "vk_steps_per_cb"));
  const kernels::Program& program = L->program;
  const VkDevice dev = device_.get();
  const BufferFactory buffers{dev, memory_};

  // Storage buffers, each followed by its guard region (bound with it, so a kernel writing past
  // N lands in the canaries).
  const VkDeviceSize guard = words_of(options_.guard_bytes);
  VkDeviceSize readback_bytes = 0;
  for (const kernels::StorageBuffer& spec : program.buffers()) {
    Loaded::Storage s;
    s.spec = &spec;
    s.data_bytes = spec.bytes;
    s.guard_bytes = guard;
    if (s.data_bytes + guard > info_.limits.max_storage_buffer_bytes)
      throw Unsupported(cat("the ", spec.name, " buffer needs ", s.data_bytes + guard,
                            " bytes; this device binds at most ", info_.limits.max_storage_buffer_bytes,
                            " (maxStorageBufferRange)"));
    s.gpu = buffers.create(s.data_bytes + guard, kStorageUsage, particle_memory, std::string(spec.name));
    name(VK_OBJECT_TYPE_BUFFER, reinterpret_cast<std::uint64_t>(s.gpu.buffer.get()), std::string(spec.name));
    if (spec.state) s.readback_data = readback_bytes, readback_bytes += s.data_bytes;
    if (guard) s.readback_guard = readback_bytes, readback_bytes += guard;
    L->storage.push_back(std::move(s));
  }
  L->params = buffers.create(sizeof(kernels::Params),
                             VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, kDeviceMemory,
                             "parameter block");
  name(VK_OBJECT_TYPE_BUFFER, reinterpret_cast<std::uint64_t>(L->params.buffer.get()), "params");
  L->readback = buffers.create(std::max<VkDeviceSize>(readback_bytes, 4), VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                               kReadbackMemory, "readback");
  name(VK_OBJECT_TYPE_BUFFER, reinterpret_cast<std::uint64_t>(L->readback.buffer.get()), "readback staging");
  auto storage_of = [&](std::uint32_t binding) -> Loaded::Storage& {
    for (auto& s : L->storage)
      if (s.spec->binding == binding) return s;
    throw Error(cat("vulkan backend: the program names binding ", binding, ", which is not one of its buffers"));
  };

  // One descriptor set: the parameter block and every storage buffer.
  std::vector<VkDescriptorSetLayoutBinding> bindings;
  bindings.push_back({kernels::kParamsBinding, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr});
  for (const auto& s : L->storage)
    bindings.push_back({s.spec->binding, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr});
  VkDescriptorSetLayoutCreateInfo layout_info{};
  layout_info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
  layout_info.bindingCount = static_cast<std::uint32_t>(bindings.size());
  layout_info.pBindings = bindings.data();
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  check(vkCreateDescriptorSetLayout(dev, &layout_info, nullptr, &set_layout), "vkCreateDescriptorSetLayout");
  L->set_layout = DescriptorSetLayout(dev, set_layout);

  const VkDescriptorPoolSize sizes[] = {{VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1},
                                        {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, static_cast<std::uint32_t>(L->storage.size())}};
  VkDescriptorPoolCreateInfo pool_info{};
  pool_info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  pool_info.maxSets = 1;
  pool_info.poolSizeCount = 2;
  pool_info.pPoolSizes = sizes;
  VkDescriptorPool descriptor_pool = VK_NULL_HANDLE;
  check(vkCreateDescriptorPool(dev, &pool_info, nullptr, &descriptor_pool), "vkCreateDescriptorPool");
  L->descriptor_pool = DescriptorPool(dev, descriptor_pool);
  VkDescriptorSetAllocateInfo set_info{};
  set_info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
  set_info.descriptorPool = descriptor_pool;
  set_info.descriptorSetCount = 1;
  set_info.pSetLayouts = &set_layout;
  check(vkAllocateDescriptorSets(dev, &set_info, &L->set), "vkAllocateDescriptorSets");

  std::vector<VkDescriptorBufferInfo> infos;
  infos.reserve(1 + L->storage.size());
  infos.push_back({L->params.buffer.get(), 0, sizeof(kernels::Params)});
  for (const auto& s : L->storage) infos.push_back({s.gpu.buffer.get(), 0, s.data_bytes + s.guard_bytes});
  std::vector<VkWriteDescriptorSet> writes;
  for (std::size_t b = 0; b < bindings.size(); ++b) {
    VkWriteDescriptorSet w{};
    w.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
    w.dstSet = L->set;
    w.dstBinding = bindings[b].binding;
    w.descriptorCount = 1;
    w.descriptorType = bindings[b].descriptorType;
    w.pBufferInfo = &infos[b];
    writes.push_back(w);
  }
  vkUpdateDescriptorSets(dev, static_cast<std::uint32_t>(writes.size()), writes.data(), 0, nullptr);

  VkPipelineLayoutCreateInfo pipeline_layout_info{};
  pipeline_layout_info.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
  pipeline_layout_info.setLayoutCount = 1;
  pipeline_layout_info.pSetLayouts = &set_layout;
  VkPipelineLayout pipeline_layout = VK_NULL_HANDLE;
  check(vkCreatePipelineLayout(dev, &pipeline_layout_info, nullptr, &pipeline_layout), "vkCreatePipelineLayout");
  L->pipeline_layout = PipelineLayout(dev, pipeline_layout);

  // Shader modules exactly as embedded (the digests prove it), one pipeline per dispatch pass
  // specialised with that pass's constants, and the barrier each pass needs after it.
  auto module_of = [&](kernels::Kernel kernel) -> VkShaderModule {
    for (const auto& [k, m] : L->modules)
      if (k == kernel) return m.get();
    const std::span<const std::uint32_t> words = kernels::spirv(kernel);
    VkShaderModuleCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
    info.codeSize = words.size_bytes();
    info.pCode = words.data();
    VkShaderModule m = VK_NULL_HANDLE;
    check(vkCreateShaderModule(dev, &info, nullptr, &m), "vkCreateShaderModule", std::string(kernels::name(kernel)));
    L->modules.emplace_back(kernel, ShaderModule(dev, m));
    L->digests.push_back(ModuleDigest{std::string(kernels::name(kernel)), fnv1a64(info.pCode, info.codeSize),
                                      info.codeSize});
    name(VK_OBJECT_TYPE_SHADER_MODULE, reinterpret_cast<std::uint64_t>(m), std::string(kernels::name(kernel)));
    return m;
  };
  const auto& passes = program.step_passes();
  const bool any_fill = std::any_of(passes.begin(), passes.end(),
                                    [](const kernels::Pass& candidate) { return candidate.kind == kernels::PassKind::fill_zero; });
  const VkPipelineStageFlags next_stages =
      VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | (any_fill ? VK_PIPELINE_STAGE_TRANSFER_BIT : 0);
  const VkAccessFlags next_access =
      VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | (any_fill ? VK_ACCESS_TRANSFER_WRITE_BIT : 0);
  for (const kernels::Pass& pass : passes) {
    PassCommands pc;
    pc.pass = &pass;
    pc.name = kernels::pass_name(pass, program.buffers());
    std::vector<std::uint32_t> written = pass.writes;
    if (pass.kind == kernels::PassKind::fill_zero) {
      Loaded::Storage& s = storage_of(pass.fill_binding);
      pc.fill_buffer = s.gpu.buffer.get();
      pc.fill_bytes = s.data_bytes;  // the guard keeps its canaries
      if (written.empty()) written.push_back(pass.fill_binding);
      pc.src_stage = VK_PIPELINE_STAGE_TRANSFER_BIT;
    } else {
      const std::string pass_name(kernels::name(pass.kernel));
      std::vector<VkSpecializationMapEntry> entries;
      std::vector<std::uint32_t> values;
      for (const kernels::SpecConstant& c : pass.spec) {
        entries.push_back({c.id, static_cast<std::uint32_t>(4 * values.size()), 4});
        values.push_back(c.value);
      }
      VkSpecializationInfo spec{};
      spec.mapEntryCount = static_cast<std::uint32_t>(entries.size());
      spec.pMapEntries = entries.data();
      spec.dataSize = 4 * values.size();
      spec.pData = values.data();
      VkComputePipelineCreateInfo info{};
      info.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
      info.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
      info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
      info.stage.module = module_of(pass.kernel);
      info.stage.pName = "main";
      info.stage.pSpecializationInfo = &spec;
      info.layout = pipeline_layout;
      VkPipeline pipeline = VK_NULL_HANDLE;
      check(vkCreateComputePipelines(dev, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline), "vkCreateComputePipelines",
            cat("building the ", pass_name, " pipeline (work-group size ", pass.workgroup_size, ")"));
      L->pipelines.emplace_back(dev, pipeline);
      name(VK_OBJECT_TYPE_PIPELINE, reinterpret_cast<std::uint64_t>(pipeline), pass_name);
      pc.pipeline = pipeline;
      pc.groups = kernels::dispatch_size(pass.invocations, pass.workgroup_size, info_.limits);
      pc.src_stage = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;
      L->pairs_per_step += static_cast<double>(pass.invocations) *
                           static_cast<double>(pass.candidates ? pass.candidates : static_cast<std::uint64_t>(p.particles));
    }
    const VkAccessFlags src_access = pass.kind == kernels::PassKind::fill_zero ? VK_ACCESS_TRANSFER_WRITE_BIT
                                                                               : VK_ACCESS_SHADER_WRITE_BIT;
    pc.dst_stage = next_stages;
    if (global_barrier)
      pc.global = VkMemoryBarrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER, nullptr, src_access, next_access};
    else
      for (std::uint32_t binding : written)
        pc.barriers.push_back(buffer_barrier(storage_of(binding).gpu.buffer.get(), src_access, next_access));
    L->passes.push_back(std::move(pc));
  }

  // Upload: the state and the guard patterns through one staging buffer; buffers that start
  // zeroed are filled on the device (staging them would double the host memory a large N needs:
  // the grid's buffers are most of the total, see kernels::Program::staging_bytes).
  {
    const auto contents = program.upload_contents(initial);
    auto staged = [&](std::size_t b) { return b < contents.size() && !contents[b].empty(); };
    VkDeviceSize staging_bytes = sizeof(kernels::Params);
    for (std::size_t b = 0; b < L->storage.size(); ++b)
      staging_bytes += (staged(b) ? L->storage[b].data_bytes : 0) + L->storage[b].guard_bytes;
    AllocatedBuffer staging = buffers.create(staging_bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, kUploadMemory, "upload");
    std::vector<VkDeviceSize> offsets;  // of each buffer's data (staged) or guard (zero-filled)
    VkDeviceSize at = 0;
    for (std::size_t b = 0; b < L->storage.size(); ++b) {
      const auto& s = L->storage[b];
      offsets.push_back(at);
      std::byte* dst = staging.mapped + at;
      if (staged(b)) {
        const std::size_t copied = std::min<std::size_t>(contents[b].size(), s.data_bytes);
        std::memcpy(dst, contents[b].data(), copied);
        std::memset(dst + copied, 0, s.data_bytes - copied);
        dst += s.data_bytes;
        at += s.data_bytes;
      }
      for (VkDeviceSize g = 0; g < s.guard_bytes; g += 4) std::memcpy(dst + g, &kGuardPattern, 4);
      at += s.guard_bytes;
    }
    std::memcpy(staging.mapped + at, &program.params(), sizeof(kernels::Params));
    if (!staging.coherent) {
      VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, staging.memory.get(), 0, VK_WHOLE_SIZE};
      check(vkFlushMappedMemoryRanges(dev, 1, &range), "vkFlushMappedMemoryRanges", "uploading the state");
    }
    submit_and_wait(
        [&](VkCommandBuffer cb) {
          std::vector<VkBufferMemoryBarrier> after;
          for (std::size_t b = 0; b < L->storage.size(); ++b) {
            const auto& s = L->storage[b];
            if (staged(b)) {
              const VkBufferCopy region{offsets[b], 0, s.data_bytes + s.guard_bytes};
              vkCmdCopyBuffer(cb, staging.buffer.get(), s.gpu.buffer.get(), 1, &region);
            } else {
              vkCmdFillBuffer(cb, s.gpu.buffer.get(), 0, s.data_bytes, 0);  // data sizes are whole words
              if (s.guard_bytes) {
                const VkBufferCopy guard_region{offsets[b], s.data_bytes, s.guard_bytes};
                vkCmdCopyBuffer(cb, staging.buffer.get(), s.gpu.buffer.get(), 1, &guard_region);
              }
            }
            after.push_back(buffer_barrier(s.gpu.buffer.get(), VK_ACCESS_TRANSFER_WRITE_BIT,
                                           VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT |
                                               VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT));
          }
          const VkBufferCopy params_region{at, 0, sizeof(kernels::Params)};
          vkCmdCopyBuffer(cb, staging.buffer.get(), L->params.buffer.get(), 1, &params_region);
          after.push_back(buffer_barrier(L->params.buffer.get(), VK_ACCESS_TRANSFER_WRITE_BIT,
                                         VK_ACCESS_UNIFORM_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT));
          vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT,
                               VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr,
                               static_cast<std::uint32_t>(after.size()), after.data(), 0, nullptr);
        },
        "uploading the initial state");
  }

  // Readback: the state buffers and every guard region into host memory, recorded once.
  {
    L->readback_commands = allocate(dev, pool_.get());
    VkCommandBuffer cb = L->readback_commands.get();
    begin(cb, 0);
    std::vector<VkBufferMemoryBarrier> before;
    for (const auto& s : L->storage)
      before.push_back(buffer_barrier(s.gpu.buffer.get(), VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT,
                                      VK_ACCESS_TRANSFER_READ_BIT));
    vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                         VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, static_cast<std::uint32_t>(before.size()),
                         before.data(), 0, nullptr);
    for (const auto& s : L->storage) {
      std::vector<VkBufferCopy> regions;
      if (s.spec->state) regions.push_back({0, s.readback_data, s.data_bytes});
      if (s.guard_bytes) regions.push_back({s.data_bytes, s.readback_guard, s.guard_bytes});
      if (!regions.empty())
        vkCmdCopyBuffer(cb, s.gpu.buffer.get(), L->readback.buffer.get(), static_cast<std::uint32_t>(regions.size()),
                        regions.data());
    }
    // Waiting for the fence makes the copies available, not visible to the host: this does.
    const VkBufferMemoryBarrier to_host =
        buffer_barrier(L->readback.buffer.get(), VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_HOST_READ_BIT);
    vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 0, nullptr, 1, &to_host, 0,
                         nullptr);
    check(vkEndCommandBuffer(cb), "vkEndCommandBuffer", "recording the readback");
  }

  // Timestamps around each batch, in their own command buffers so that the step buffers can be
  // re-submitted unchanged.
  if (timestamp_valid_bits_) {
    VkQueryPoolCreateInfo query_info{};
    query_info.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
    query_info.queryType = VK_QUERY_TYPE_TIMESTAMP;
    query_info.queryCount = 2;
    VkQueryPool queries = VK_NULL_HANDLE;
    check(vkCreateQueryPool(dev, &query_info, nullptr, &queries), "vkCreateQueryPool");
    L->timestamps = QueryPool(dev, queries);
    L->timing_begin = allocate(dev, pool_.get());
    begin(L->timing_begin.get(), 0);
    vkCmdResetQueryPool(L->timing_begin.get(), queries, 0, 2);
    vkCmdWriteTimestamp(L->timing_begin.get(), VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries, 0);
    check(vkEndCommandBuffer(L->timing_begin.get()), "vkEndCommandBuffer", "recording the start timestamp");
    L->timing_end = allocate(dev, pool_.get());
    begin(L->timing_end.get(), 0);
    vkCmdWriteTimestamp(L->timing_end.get(), VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries, 1);
    check(vkEndCommandBuffer(L->timing_end.get()), "vkEndCommandBuffer", "recording the end timestamp");
  }
  loaded_ = std::move(L);
}

VkCommandBuffer VulkanBackend::step_commands(int steps) {
  auto& cache = loaded_->step_buffers;
  for (auto it = cache.begin(); it != cache.end(); ++it)
    if (it->first == steps) {
      std::rotate(it, it + 1, cache.end());  // most recently used last
      return cache.back().second.get();
    }
  // A few distinct batch sizes are kept (a benchmark's warm-up and timed batch, the remainder).
  constexpr std::size_t kCachedBuffers = 4;
  if (cache.size() >= kCachedBuffers) cache.erase(cache.begin());

  CommandBuffer buffer = allocate(device_.get(), pool_.get());
  VkCommandBuffer cb = buffer.get();
  // Simultaneous use: a batch longer than kMaxStepsPerCommandBuffer lists this buffer several
  // times in one submission.
  begin(cb, VK_COMMAND_BUFFER_USAGE_SIMULTANEOUS_USE_BIT);
  record_steps(cb, steps);
  check(vkEndCommandBuffer(cb), "vkEndCommandBuffer", cat("recording ", steps, " steps"));
  cache.emplace_back(steps, std::move(buffer));
  ++loaded_->recorded_step_buffers;
  return cb;
}

void VulkanBackend::record_pass(VkCommandBuffer cb, const PassCommands& pc) {
  if (pc.pass->kind == kernels::PassKind::fill_zero) {
    vkCmdFillBuffer(cb, pc.fill_buffer, 0, pc.fill_bytes, 0);
  } else {
    vkCmdBindPipeline(cb, VK_PIPELINE_BIND_POINT_COMPUTE, pc.pipeline);
    vkCmdDispatch(cb, pc.groups.x, pc.groups.y, 1);
  }
}

void VulkanBackend::record_barrier(VkCommandBuffer cb, const PassCommands& pc) const {
  if (options_.skip_barriers) return;
  if (pc.global)
    vkCmdPipelineBarrier(cb, pc.src_stage, pc.dst_stage, 0, 1, &*pc.global, 0, nullptr, 0, nullptr);
  else
    vkCmdPipelineBarrier(cb, pc.src_stage, pc.dst_stage, 0, 0, nullptr, static_cast<std::uint32_t>(pc.barriers.size()),
                         pc.barriers.data(), 0, nullptr);
}

void VulkanBackend::record_steps(VkCommandBuffer cb, int steps) const {
  vkCmdBindDescriptorSets(cb, VK_PIPELINE_BIND_POINT_COMPUTE, loaded_->pipeline_layout.get(), 0, 1, &loaded_->set, 0,
                          nullptr);
  for (int s = 0; s < steps; ++s) {
    for (const auto& pc : loaded_->passes) {
      record_pass(cb, pc);
      // The last pass's barrier orders this step before the next, also across command buffers
      // (barriers apply in submission order).
      record_barrier(cb, pc);
    }
  }
}

BatchTiming VulkanBackend::step(int k) {
  if (!loaded_) throw Error("vulkan backend: step before load");
  if (lost_) throw Error("vulkan backend: the device was lost or hung; create a new backend");
  if (k < 0) throw InvalidInput(cat("step count must not be negative (got ", k, ")"));
  BatchTiming t;
  t.steps = k;
  t.source = timestamp_valid_bits_ ? TimingSource::gpu_timestamps : TimingSource::wall_clock;
  if (k == 0) return t;

  const auto start = Clock::now();
  std::vector<VkCommandBuffer> list;
  const int per_buffer = loaded_->steps_per_command_buffer;
  const int full = k / per_buffer, rest = k % per_buffer;
  if (full > 0) list.insert(list.end(), static_cast<std::size_t>(full), step_commands(per_buffer));
  if (rest > 0) list.push_back(step_commands(rest));
  const double recording = seconds_since(start);  // host work too (a new batch size is recorded once)
  BatchTiming r = run_batch(list, k, cat(k, " steps"));
  r.cpu_seconds += recording;
  r.wall_seconds += recording;
  return r;
}

BatchTiming VulkanBackend::run_batch(const std::vector<VkCommandBuffer>& body, int k, const std::string& what) {
  BatchTiming t;
  t.steps = k;
  t.source = timestamp_valid_bits_ ? TimingSource::gpu_timestamps : TimingSource::wall_clock;
  const auto start = Clock::now();
  std::vector<VkCommandBuffer> list;
  list.reserve(body.size() + 2);
  if (timestamp_valid_bits_) list.push_back(loaded_->timing_begin.get());
  list.insert(list.end(), body.begin(), body.end());
  if (timestamp_valid_bits_) list.push_back(loaded_->timing_end.get());

  const auto submitted = Clock::now();
  if (hang_timeout_for_test_ > 0.0) {
    // The fence is reset and nothing is submitted to signal it: a batch that never completes.
    VkFence fence = fence_.get();
    check(vkResetFences(device_.get(), 1, &fence), "vkResetFences", what);
    wait(fence, std::exchange(hang_timeout_for_test_, 0.0), cat("a batch of ", what));
  }
  submit(list, cat("submitting ", what));
  t.cpu_seconds = seconds_since(start);

  const double expected = seconds_per_step_ > 0.0 ? seconds_per_step_ * k
                                                  : loaded_->pairs_per_step * k / kPessimisticPairsPerSecond;
  wait(fence_.get(), kHangTimeoutSeconds + 10.0 * expected, cat("a batch of ", what));
  const double waited = seconds_since(submitted);
  t.wall_seconds = seconds_since(start);

  t.device_seconds = 0.0;
  if (timestamp_valid_bits_) {
    std::uint64_t stamps[2] = {0, 0};
    check(vkGetQueryPoolResults(device_.get(), loaded_->timestamps.get(), 0, 2, sizeof(stamps), stamps,
                                sizeof(std::uint64_t), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
          "vkGetQueryPoolResults", "reading the batch's timestamps");
    const std::uint64_t mask =
        timestamp_valid_bits_ >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << timestamp_valid_bits_) - 1;
    const std::uint64_t ticks = (stamps[1] - stamps[0]) & mask;  // modular: survives a wrap-around
    t.device_seconds = static_cast<double>(ticks) * timestamp_period_ns_ * 1e-9;
  }
  if (t.device_seconds <= 0.0) {
    // No timestamps, or a driver whose timer reads zero: wall time around submit + finish.
    t.device_seconds = waited;
    t.source = TimingSource::wall_clock;
  }
  seconds_per_step_ = t.device_seconds / k;
  return t;
}

PassProfile VulkanBackend::profile(int k) {
  if (!loaded_) throw Error("vulkan backend: profile before load");
  if (lost_) throw Error("vulkan backend: the device was lost or hung; create a new backend");
  if (k < 0) throw InvalidInput(cat("step count must not be negative (got ", k, ")"));
  if (!timestamp_valid_bits_) {
    PassProfile p = Backend::profile(k);
    p.unavailable = cat("the compute queue of ", info_.device, " has no timestamps: no per-pass times");
    return p;
  }
  Loaded& L = *loaded_;
  const VkDevice dev = device_.get();
  const auto per_step = static_cast<std::uint32_t>(2 * L.passes.size());
  const int chunk_steps = std::max(1, std::min(k, kProfileChunkSteps));
  const std::uint32_t needed = per_step * static_cast<std::uint32_t>(chunk_steps);
  if (L.profile_query_count < needed) {
    VkQueryPoolCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
    info.queryType = VK_QUERY_TYPE_TIMESTAMP;
    info.queryCount = needed;
    VkQueryPool pool = VK_NULL_HANDLE;
    check(vkCreateQueryPool(dev, &info, nullptr, &pool), "vkCreateQueryPool", "the per-pass profile's timestamps");
    L.profile_queries = QueryPool(dev, pool);
    L.profile_query_count = needed;
  }
  PassProfile out;
  out.steps = k;
  out.source = TimingSource::gpu_timestamps;
  std::vector<std::size_t> slot;  // pass -> its entry in out.passes (same names summed)
  for (const auto& pc : L.passes) {
    auto it = std::find_if(out.passes.begin(), out.passes.end(), [&](const PassTime& t) { return t.pass == pc.name; });
    if (it == out.passes.end()) it = out.passes.insert(out.passes.end(), PassTime{pc.name, 0.0, 0});
    slot.push_back(static_cast<std::size_t>(it - out.passes.begin()));
  }
  const std::uint64_t mask =
      timestamp_valid_bits_ >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << timestamp_valid_bits_) - 1;
  auto seconds = [&](std::uint64_t from, std::uint64_t to) {
    return static_cast<double>((to - from) & mask) * timestamp_period_ns_ * 1e-9;
  };
  const VkQueryPool pool = L.profile_queries.get();
  std::vector<std::uint64_t> stamps(needed);
  for (int done = 0; done < k;) {
    const int steps = std::min(chunk_steps, k - done);
    const std::uint32_t count = per_step * static_cast<std::uint32_t>(steps);
    const double expected = seconds_per_step_ > 0.0 ? seconds_per_step_ * steps
                                                    : L.pairs_per_step * steps / kPessimisticPairsPerSecond;
    submit_and_wait(
        [&](VkCommandBuffer cb) {
          vkCmdResetQueryPool(cb, pool, 0, count);
          vkCmdBindDescriptorSets(cb, VK_PIPELINE_BIND_POINT_COMPUTE, L.pipeline_layout.get(), 0, 1, &L.set, 0, nullptr);
          std::uint32_t q = 0;
          for (int s = 0; s < steps; ++s)
            for (const auto& pc : L.passes) {
              vkCmdWriteTimestamp(cb, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, pool, q++);
              record_pass(cb, pc);
              vkCmdWriteTimestamp(cb, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, pool, q++);
              record_barrier(cb, pc);
            }
        },
        "a profiled chunk of steps", kHangTimeoutSeconds + 10.0 * expected);
    check(vkGetQueryPoolResults(dev, pool, 0, count, count * sizeof(std::uint64_t), stamps.data(), sizeof(std::uint64_t),
                                VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
          "vkGetQueryPoolResults", "reading the per-pass timestamps");
    out.device_seconds += seconds(stamps[0], stamps[count - 1]);
    for (int s = 0; s < steps; ++s)
      for (std::size_t i = 0; i < L.passes.size(); ++i) {
        const std::size_t at = static_cast<std::size_t>(s) * per_step + 2 * i;
        PassTime& t = out.passes[slot[i]];
        t.device_seconds += seconds(stamps[at], stamps[at + 1]);
        ++t.executions;
      }
    done += steps;
  }
  if (out.device_seconds <= 0.0) {
    out.unavailable = cat("the timestamps of ", info_.device, " read zero: no per-pass times");
    out.passes.clear();
  }
  return out;
}

namespace {

void invalidate(VkDevice device, const AllocatedBuffer& b) {
  if (b.coherent) return;
  VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, b.memory.get(), 0, VK_WHOLE_SIZE};
  check(vkInvalidateMappedMemoryRanges(device, 1, &range), "vkInvalidateMappedMemoryRanges", "reading back");
}

}  // namespace

ParticleState VulkanBackend::read_state() {
  if (!loaded_) throw Error("vulkan backend: read_state before load");
  if (lost_) throw Error("vulkan backend: the device was lost or hung; create a new backend");
  submit({loaded_->readback_commands.get()}, "reading the state back");
  wait(fence_.get(), kHangTimeoutSeconds, "reading the state back");
  invalidate(device_.get(), loaded_->readback);
  std::vector<std::vector<std::byte>> contents;
  for (const auto& s : loaded_->storage) {
    contents.emplace_back();
    if (!s.spec->state) continue;
    const std::byte* src = loaded_->readback.mapped + s.readback_data;
    contents.back().assign(src, src + s.data_bytes);
  }
  return loaded_->program.read_state(contents);
}

std::uint64_t VulkanBackend::corrupted_guard_bytes() {
  if (!loaded_ || options_.guard_bytes == 0) return 0;
  (void)read_state();  // copies the guard regions too
  std::uint64_t changed = 0;
  const auto* pattern = reinterpret_cast<const std::byte*>(&kGuardPattern);
  for (const auto& s : loaded_->storage) {
    const std::byte* guard = loaded_->readback.mapped + s.readback_guard;
    for (VkDeviceSize i = 0; i < s.guard_bytes; ++i)
      if (guard[i] != pattern[i % 4]) ++changed;
  }
  return changed;
}

std::uint32_t VulkanBackend::loaded_particles() const { return loaded_ ? loaded_->program.params().n : 0; }

std::vector<float> VulkanBackend::loaded_box_outline() const {
  if (!loaded_) return {};
  const kernels::Params& p = loaded_->program.params();
  return draw::box_outline_vertices(p.box_min, p.box_max, loaded_dimension_);
}

VkBuffer VulkanBackend::storage_buffer(std::string_view buffer_name) const {
  if (!loaded_) throw Error("vulkan backend: draw before load");
  for (const auto& s : loaded_->storage)
    if (s.spec->name == buffer_name) return s.gpu.buffer.get();
  throw Error(cat("vulkan backend: the program has no '", buffer_name, "' buffer to draw from"));
}

NeighborMode VulkanBackend::active_neighbor_mode() const {
  return loaded_ ? loaded_->program.neighbor_mode() : NeighborMode::automatic;
}

std::vector<ModuleDigest> VulkanBackend::module_digests() const {
  return loaded_ ? loaded_->digests : std::vector<ModuleDigest>{};
}

int VulkanBackend::recorded_step_buffers() const { return loaded_ ? loaded_->recorded_step_buffers : 0; }

void VulkanBackend::override_kernel_particle_count_for_test(std::uint32_t n) {
  if (!loaded_) throw Error("vulkan backend: override before load");
  const VkBuffer params = loaded_->params.buffer.get();
  submit_and_wait(
      [&](VkCommandBuffer cb) {
        // Earlier dispatches read the block: they finish before it is overwritten.
        vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0,
                             nullptr, 0, nullptr);
        vkCmdUpdateBuffer(cb, params, offsetof(kernels::Params, n), sizeof(n), &n);
        const VkBufferMemoryBarrier after =
            buffer_barrier(params, VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_UNIFORM_READ_BIT);
        vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 0, nullptr, 1,
                             &after, 0, nullptr);
      },
      "overriding the kernels' particle count");
}

}  // namespace sph::vulkan
