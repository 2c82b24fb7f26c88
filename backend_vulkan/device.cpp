#include "backend_vulkan/device.hpp"

#include <algorithm>
#include <bit>
#include <cstring>

#include "backend_vulkan/check.hpp"
#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::vulkan {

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
  if (best == UINT32_MAX) throw Unsupported(cat("this Vulkan device offers no ", wish.purpose, " memory type"));
  return best;
}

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

void begin_commands(VkCommandBuffer cb, VkCommandBufferUsageFlags flags, std::string_view what) {
  VkCommandBufferBeginInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  info.flags = flags;
  check(vkBeginCommandBuffer(cb, &info), "vkBeginCommandBuffer", what);
}

void end_commands(VkCommandBuffer cb, std::string_view what) {
  check(vkEndCommandBuffer(cb), "vkEndCommandBuffer", what);
}

Device::Device(const Instance& instance, const PhysicalDevice& chosen, VkSurfaceKHR surface)
    : instance_(instance), physical_(chosen.handle), info_(chosen.info), presents_(surface != VK_NULL_HANDLE) {
  vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(physical_, &props);
  limits_ = props.limits;
  timestamp_period_ns_ = props.limits.timestampPeriod;

  std::uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &count, families.data());
  auto can_present = [&](std::uint32_t family) {
    VkBool32 supported = VK_FALSE;
    check(vkGetPhysicalDeviceSurfaceSupportKHR(physical_, family, surface, &supported),
          "vkGetPhysicalDeviceSurfaceSupportKHR");
    return supported == VK_TRUE;
  };
  int best_score = -1;
  for (std::uint32_t f = 0; f < count; ++f) {
    if (!(families[f].queueFlags & VK_QUEUE_COMPUTE_BIT) || families[f].queueCount == 0) continue;
    if (presents_ && (!(families[f].queueFlags & VK_QUEUE_GRAPHICS_BIT) || !can_present(f))) continue;
    const int score = (families[f].timestampValidBits ? 2 : 0) + ((families[f].queueFlags & VK_QUEUE_GRAPHICS_BIT) ? 1 : 0);
    if (score > best_score) best_score = score, queue_family_ = f;
  }
  if (best_score < 0)
    throw Unsupported(cat("the Vulkan device ", info_.device, " has no compute queue",
                          presents_ ? " that also draws and presents to this window" : ""));
  graphics_queue_ = (families[queue_family_].queueFlags & VK_QUEUE_GRAPHICS_BIT) != 0;
  timestamp_valid_bits_ = timestamp_period_ns_ > 0.0 ? families[queue_family_].timestampValidBits : 0;

  create(false);
}

void Device::recreate(bool robust_buffer_access) {
  fence_ = Fence();
  pool_ = CommandPool();
  device_ = LogicalDevice();
  create(robust_buffer_access);
}

void Device::create(bool robust_buffer_access) {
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
  if (presents_) extensions.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  // The driver's statistics of compiled pipelines (register counts and the like), where offered:
  // the extension and its feature, which needs vkGetPhysicalDeviceFeatures2 (Vulkan 1.1).
  VkPhysicalDevicePipelineExecutablePropertiesFeaturesKHR executable_features{};
  executable_features.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PIPELINE_EXECUTABLE_PROPERTIES_FEATURES_KHR;
  bool executables = false;
  for (std::uint32_t e = 0; e < ext_count; ++e)
    executables = executables ||
                  std::strcmp(available[e].extensionName, VK_KHR_PIPELINE_EXECUTABLE_PROPERTIES_EXTENSION_NAME) == 0;
  if (executables && instance_.api_version() >= VK_API_VERSION_1_1) {
    VkPhysicalDeviceFeatures2 features2{};
    features2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2;
    features2.pNext = &executable_features;
    vkGetPhysicalDeviceFeatures2(physical_, &features2);
  }
  executables = executables && executable_features.pipelineExecutableInfo == VK_TRUE;
  if (executables) extensions.push_back(VK_KHR_PIPELINE_EXECUTABLE_PROPERTIES_EXTENSION_NAME);
  executable_features.pNext = nullptr;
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
  if (executables) device_info.pNext = &executable_features;
  VkDevice device = VK_NULL_HANDLE;
  check(vkCreateDevice(physical_, &device_info, nullptr, &device), "vkCreateDevice", info_.device);
  device_ = LogicalDevice(device);
  pipeline_executables_ = nullptr;
  pipeline_statistics_ = nullptr;
  if (executables) {
    pipeline_executables_ = reinterpret_cast<PFN_vkGetPipelineExecutablePropertiesKHR>(
        vkGetDeviceProcAddr(device, "vkGetPipelineExecutablePropertiesKHR"));
    pipeline_statistics_ = reinterpret_cast<PFN_vkGetPipelineExecutableStatisticsKHR>(
        vkGetDeviceProcAddr(device, "vkGetPipelineExecutableStatisticsKHR"));
    if (!pipeline_executables_ || !pipeline_statistics_) pipeline_executables_ = nullptr, pipeline_statistics_ = nullptr;
  }
  vkGetDeviceQueue(device, queue_family_, 0, &queue_);
  pool_ = create_command_pool(0, "the device's command pool");
  fence_ = create_fence("the device's fence");
}

double Device::timestamp_seconds(std::uint64_t from, std::uint64_t to) const {
  const std::uint64_t mask =
      timestamp_valid_bits_ >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << timestamp_valid_bits_) - 1;
  return static_cast<double>((to - from) & mask) * timestamp_period_ns_ * 1e-9;
}

void Device::name(VkObjectType type, std::uint64_t handle, const std::string& what) const {
  if (instance_.validating()) instance_.name_object(device_.get(), type, handle, what);
}

Memory Device::allocate_memory(const VkMemoryRequirements& req, const MemoryWish& wish, const std::string& what) const {
  VkMemoryAllocateInfo alloc{};
  alloc.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
  alloc.allocationSize = req.size;
  alloc.memoryTypeIndex = find_memory_type(memory_, req.memoryTypeBits, wish);
  VkDeviceMemory mem = VK_NULL_HANDLE;
  check(vkAllocateMemory(device_.get(), &alloc, nullptr, &mem), "vkAllocateMemory",
        cat("allocating ", req.size, " bytes of ", wish.purpose, " memory for the ", what));
  return Memory(device_.get(), mem);
}

AllocatedBuffer Device::create_buffer(VkDeviceSize size, VkBufferUsageFlags usage, const MemoryWish& wish,
                                      const std::string& what) const {
  const VkDevice device = device_.get();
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
  const std::uint32_t type = find_memory_type(memory_, req.memoryTypeBits, wish);
  b.memory = allocate_memory(req, wish, cat(what, " buffer"));
  check(vkBindBufferMemory(device, raw, b.memory.get(), 0), "vkBindBufferMemory", what);

  b.coherent = (memory_.memoryTypes[type].propertyFlags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT) != 0;
  if (wish.required & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) {
    void* p = nullptr;
    check(vkMapMemory(device, b.memory.get(), 0, VK_WHOLE_SIZE, 0, &p), "vkMapMemory", what);
    b.mapped = static_cast<std::byte*>(p);
  }
  return b;
}

void Device::flush(const AllocatedBuffer& b, const std::string& what) const {
  if (b.coherent) return;
  VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, b.memory.get(), 0, VK_WHOLE_SIZE};
  check(vkFlushMappedMemoryRanges(device_.get(), 1, &range), "vkFlushMappedMemoryRanges", what);
}

void Device::invalidate(const AllocatedBuffer& b, const std::string& what) const {
  if (b.coherent) return;
  VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, b.memory.get(), 0, VK_WHOLE_SIZE};
  check(vkInvalidateMappedMemoryRanges(device_.get(), 1, &range), "vkInvalidateMappedMemoryRanges", what);
}

ShaderModule Device::create_shader_module(std::span<const std::uint32_t> words, const std::string& what) const {
  VkShaderModuleCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
  info.codeSize = words.size_bytes();
  info.pCode = words.data();
  VkShaderModule m = VK_NULL_HANDLE;
  check(vkCreateShaderModule(device_.get(), &info, nullptr, &m), "vkCreateShaderModule", what);
  return ShaderModule(device_.get(), m);
}

CommandPool Device::create_command_pool(VkCommandPoolCreateFlags flags, const std::string& what) const {
  VkCommandPoolCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
  info.flags = flags;
  info.queueFamilyIndex = queue_family_;
  VkCommandPool pool = VK_NULL_HANDLE;
  check(vkCreateCommandPool(device_.get(), &info, nullptr, &pool), "vkCreateCommandPool", what);
  return CommandPool(device_.get(), pool);
}

CommandBuffer Device::allocate_commands(VkCommandPool pool, const std::string& what) const {
  if (pool == VK_NULL_HANDLE) pool = pool_.get();
  VkCommandBufferAllocateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
  info.commandPool = pool;
  info.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  info.commandBufferCount = 1;
  VkCommandBuffer cb = VK_NULL_HANDLE;
  check(vkAllocateCommandBuffers(device_.get(), &info, &cb), "vkAllocateCommandBuffers", what);
  return CommandBuffer(device_.get(), pool, cb);
}

Fence Device::create_fence(const std::string& what) const {
  VkFenceCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
  VkFence fence = VK_NULL_HANDLE;
  check(vkCreateFence(device_.get(), &info, nullptr, &fence), "vkCreateFence", what);
  return Fence(device_.get(), fence);
}

Semaphore Device::create_semaphore(const std::string& what) const {
  VkSemaphoreCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO;
  VkSemaphore s = VK_NULL_HANDLE;
  check(vkCreateSemaphore(device_.get(), &info, nullptr, &s), "vkCreateSemaphore", what);
  return Semaphore(device_.get(), s);
}

void Device::submit(const std::vector<VkCommandBuffer>& buffers, const std::string& what) {
  VkSubmitInfo info{};
  info.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  info.commandBufferCount = static_cast<std::uint32_t>(buffers.size());
  info.pCommandBuffers = buffers.data();
  VkFence fence = fence_.get();
  check(vkResetFences(device_.get(), 1, &fence), "vkResetFences", what);
  if (fault_ && fault_->drop_submission()) return;  // a batch that never completes
  const VkResult r = vkQueueSubmit(queue_, 1, &info, fence);
  if (r == VK_ERROR_DEVICE_LOST) lost_ = true;
  check(r, "vkQueueSubmit", what);
}

void Device::wait(VkFence fence, double timeout_s, const std::string& what) {
  if (fault_) timeout_s = fault_->wait_timeout(timeout_s);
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

void Device::submit_and_wait(const std::function<void(VkCommandBuffer)>& record, const std::string& what,
                             double timeout_s) {
  CommandBuffer cb = allocate_commands(VK_NULL_HANDLE, what);
  begin_commands(cb.get(), VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT, what);
  record(cb.get());
  end_commands(cb.get(), what);
  submit({cb.get()}, what);
  wait(fence_.get(), timeout_s, what);
}

namespace {
// Vulkan's two-call enumeration: the count, then that many structures of type `type`.
template <class T, class F>
std::vector<T> enumerate_structures(VkStructureType type, const char* what, F&& call) {
  std::uint32_t n = 0;
  check(call(&n, nullptr), what);
  std::vector<T> out(n);
  for (auto& e : out) e.sType = type;
  check(call(&n, out.data()), what);
  out.resize(n);
  return out;
}
}  // namespace

std::vector<std::pair<std::string, double>> Device::pipeline_statistics(VkPipeline pipeline) const {
  std::vector<std::pair<std::string, double>> out;
  if (!pipeline_statistics_) return out;
  VkPipelineInfoKHR info{};
  info.sType = VK_STRUCTURE_TYPE_PIPELINE_INFO_KHR;
  info.pipeline = pipeline;
  const auto executables = enumerate_structures<VkPipelineExecutablePropertiesKHR>(
      VK_STRUCTURE_TYPE_PIPELINE_EXECUTABLE_PROPERTIES_KHR, "vkGetPipelineExecutablePropertiesKHR",
      [&](std::uint32_t* n, VkPipelineExecutablePropertiesKHR* e) { return pipeline_executables_(device_.get(), &info, n, e); });
  const auto count = static_cast<std::uint32_t>(executables.size());
  for (std::uint32_t x = 0; x < count; ++x) {
    VkPipelineExecutableInfoKHR which{};
    which.sType = VK_STRUCTURE_TYPE_PIPELINE_EXECUTABLE_INFO_KHR;
    which.pipeline = pipeline;
    which.executableIndex = x;
    const auto stats = enumerate_structures<VkPipelineExecutableStatisticKHR>(
        VK_STRUCTURE_TYPE_PIPELINE_EXECUTABLE_STATISTIC_KHR, "vkGetPipelineExecutableStatisticsKHR",
        [&](std::uint32_t* n, VkPipelineExecutableStatisticKHR* st) { return pipeline_statistics_(device_.get(), &which, n, st); });
    const auto n = static_cast<std::uint32_t>(stats.size());
    const std::string prefix = count > 1 ? std::string(executables[x].name) + ": " : std::string();
    for (std::uint32_t k = 0; k < n; ++k) {
      const VkPipelineExecutableStatisticKHR& st = stats[k];
      double v = 0.0;
      switch (st.format) {
        case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_BOOL32_KHR: v = st.value.b32 ? 1.0 : 0.0; break;
        case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_INT64_KHR: v = static_cast<double>(st.value.i64); break;
        case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_UINT64_KHR: v = static_cast<double>(st.value.u64); break;
        case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_FLOAT64_KHR: v = st.value.f64; break;
        default: continue;
      }
      out.emplace_back(prefix + st.name, v);
    }
  }
  return out;
}

}  // namespace sph::vulkan
