#include "backend_opengl/gl_vulkan_memory.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <vector>

#include <vulkan/vulkan.h>

#include "backend_opengl/gl.hpp"
#include "backend_opengl/gl_error.hpp"
#include "backend_opengl/gl_loader.hpp"
#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::gl {

namespace {

using Uuid = std::array<std::uint8_t, VK_UUID_SIZE>;
static_assert(VK_UUID_SIZE == GL_UUID_SIZE_EXT);

std::string hex(const Uuid& u) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (auto b : u) s += cat(digits[b >> 4], digits[b & 15]);
  return s;
}

std::string vk_result(VkResult r) {
  switch (r) {
    case VK_ERROR_OUT_OF_HOST_MEMORY: return "VK_ERROR_OUT_OF_HOST_MEMORY";
    case VK_ERROR_OUT_OF_DEVICE_MEMORY: return "VK_ERROR_OUT_OF_DEVICE_MEMORY";
    case VK_ERROR_INITIALIZATION_FAILED: return "VK_ERROR_INITIALIZATION_FAILED";
    case VK_ERROR_INCOMPATIBLE_DRIVER: return "VK_ERROR_INCOMPATIBLE_DRIVER";
    case VK_ERROR_EXTENSION_NOT_PRESENT: return "VK_ERROR_EXTENSION_NOT_PRESENT";
    case VK_ERROR_TOO_MANY_OBJECTS: return "VK_ERROR_TOO_MANY_OBJECTS";
    case VK_ERROR_INVALID_EXTERNAL_HANDLE: return "VK_ERROR_INVALID_EXTERNAL_HANDLE";
    default: return cat("VkResult ", static_cast<int>(r));
  }
}

// Out of memory is a request the device cannot run (sph::Unsupported), as on the GL path.
void vk_check(VkResult r, std::string_view call, std::string_view what) {
  if (r == VK_SUCCESS) return;
  const std::string message = cat("gl_memory=vulkan: ", call, " (", what, ") failed: ", vk_result(r));
  if (r == VK_ERROR_OUT_OF_DEVICE_MEMORY || r == VK_ERROR_OUT_OF_HOST_MEMORY) throw Unsupported(message);
  throw Error(message);
}

// The usage of every storage buffer: the kernels' storage binding, the copies (upload, read-back,
// guard checks) and the draw path's vertex binding.
constexpr VkBufferUsageFlags kUsage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
                                      VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_VERTEX_BUFFER_BIT;

// Bytes of each Vulkan buffer beyond the GL buffer made on its memory. Mesa's llvmpipe (22.3)
// gives every buffer resource 48 bytes after its end (its rasteriser reads whole 4-pixel blocks)
// and refuses memory-object storage whose memory is not that much larger than the buffer
// (glNamedBufferStorageMemEXT then fails with GL_OUT_OF_MEMORY). The Vulkan buffer, not only the
// allocation, is made larger, so that a dedicated allocation (whose size must be the buffer's
// requirement) has the room too. No kernel or copy touches these bytes.
constexpr VkDeviceSize kImportSlack = 256;

}  // namespace

struct VulkanMemory::Impl {
  struct Allocation {
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    GLuint memory_object = 0;
    bool dedicated = false;
  };

  VkInstance instance = VK_NULL_HANDLE;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  PFN_vkGetMemoryFdKHR get_memory_fd = nullptr;
  VkPhysicalDeviceMemoryProperties memory_properties{};
  bool dedicated_only = false;  // the export needs a dedicated allocation (external buffer properties)
  bool always_dedicated = false;
  std::string name;
  std::vector<Allocation> allocations;

  ~Impl() {
    // The GL side first: the memory objects reference the Vulkan memory they imported.
    for (auto& a : allocations)
      if (a.memory_object != 0) glDeleteMemoryObjectsEXT(1, &a.memory_object);
    while (!allocations.empty()) {
      destroy(allocations.back());
      allocations.pop_back();
    }
    if (device != VK_NULL_HANDLE) vkDestroyDevice(device, nullptr);
    if (instance != VK_NULL_HANDLE) vkDestroyInstance(instance, nullptr);
  }
  void destroy(Allocation& a) const {
    if (a.buffer != VK_NULL_HANDLE) vkDestroyBuffer(device, a.buffer, nullptr);
    if (a.memory != VK_NULL_HANDLE) vkFreeMemory(device, a.memory, nullptr);
    a = {};
  }
};

VulkanMemory::VulkanMemory(bool always_dedicated) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.always_dedicated = always_dedicated;
  // The GL side: the extensions, then the UUIDs of the context's devices and driver.
  for (const char* ext : {"GL_EXT_memory_object", "GL_EXT_memory_object_fd"})
    if (!has_extension(ext))
      throw Unsupported(cat("gl_memory=vulkan needs ", ext, ", which this OpenGL context (", string(GL_RENDERER),
                            ") does not list"));
  if (glCreateMemoryObjectsEXT == nullptr || glImportMemoryFdEXT == nullptr || glNamedBufferStorageMemEXT == nullptr ||
      glGetUnsignedBytei_vEXT == nullptr || glGetUnsignedBytevEXT == nullptr || glDeleteMemoryObjectsEXT == nullptr ||
      glMemoryObjectParameterivEXT == nullptr)
    throw Unsupported("gl_memory=vulkan: glewInit left GL_EXT_memory_object(_fd) entry points unloaded");
  GLint gl_devices = 0;
  glGetIntegerv(GL_NUM_DEVICE_UUIDS_EXT, &gl_devices);
  std::vector<Uuid> gl_device_uuids(static_cast<std::size_t>(std::max(gl_devices, 0)));
  for (GLint i = 0; i < gl_devices; ++i)
    glGetUnsignedBytei_vEXT(GL_DEVICE_UUID_EXT, static_cast<GLuint>(i), gl_device_uuids[static_cast<std::size_t>(i)].data());
  Uuid gl_driver_uuid{};
  glGetUnsignedBytevEXT(GL_DRIVER_UUID_EXT, gl_driver_uuid.data());
  check("glGetUnsignedBytei_vEXT/glGetUnsignedBytevEXT (GL_DEVICE_UUID_EXT, GL_DRIVER_UUID_EXT)");
  if (gl_device_uuids.empty())
    throw Unsupported(cat("gl_memory=vulkan: the OpenGL context (", string(GL_RENDERER), ") reports no device UUID"));

  // The Vulkan side: an instance of 1.1 (external memory and the device ID properties are core there).
  std::uint32_t loader_version = VK_API_VERSION_1_0;
  if (vkEnumerateInstanceVersion(&loader_version) != VK_SUCCESS || loader_version < VK_API_VERSION_1_1)
    throw Unsupported("gl_memory=vulkan needs a Vulkan 1.1 loader");
  VkApplicationInfo app{};
  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.pApplicationName = "sph-bench gl_memory=vulkan";
  app.apiVersion = VK_API_VERSION_1_1;
  VkInstanceCreateInfo ici{};
  ici.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  ici.pApplicationInfo = &app;
  const VkResult created = vkCreateInstance(&ici, nullptr, &m.instance);
  if (created == VK_ERROR_INCOMPATIBLE_DRIVER || created == VK_ERROR_INITIALIZATION_FAILED)
    throw Unsupported(cat("gl_memory=vulkan: no Vulkan driver here (vkCreateInstance: ", vk_result(created), ")"));
  vk_check(created, "vkCreateInstance", "the memory allocator's instance");

  std::uint32_t count = 0;
  // The loader answers VK_ERROR_INITIALIZATION_FAILED where its drivers find no device: none to match.
  const VkResult enumerated = vkEnumeratePhysicalDevices(m.instance, &count, nullptr);
  if (enumerated == VK_ERROR_INITIALIZATION_FAILED) count = 0;
  else vk_check(enumerated, "vkEnumeratePhysicalDevices", "count");
  std::vector<VkPhysicalDevice> physicals(count);
  if (count > 0)
    vk_check(vkEnumeratePhysicalDevices(m.instance, &count, physicals.data()), "vkEnumeratePhysicalDevices", "list");
  physicals.resize(count);
  std::string seen;  // what each Vulkan device reported, for the refusal
  VkPhysicalDevice fallback = VK_NULL_HANDLE;
  std::string fallback_name;
  for (VkPhysicalDevice p : physicals) {
    VkPhysicalDeviceIDProperties id{};
    id.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_ID_PROPERTIES;
    VkPhysicalDeviceProperties2 props{};
    props.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
    props.pNext = &id;
    vkGetPhysicalDeviceProperties2(p, &props);
    Uuid device_uuid{}, driver_uuid{};
    std::memcpy(device_uuid.data(), id.deviceUUID, VK_UUID_SIZE);
    std::memcpy(driver_uuid.data(), id.driverUUID, VK_UUID_SIZE);
    seen += cat(seen.empty() ? "" : "; ", props.properties.deviceName, ": device ", hex(device_uuid), " driver ",
                hex(driver_uuid));
    if (props.properties.apiVersion < VK_API_VERSION_1_1) continue;
    // EXT_external_objects: memory can be shared where the driver UUIDs are equal and the Vulkan
    // device's UUID is one of the GL context's. A device that matches by device UUID only is kept
    // as the fallback: two APIs of one vendor's driver may report different driver UUIDs for the
    // same GPU, and an import that cannot work fails in glImportMemoryFdEXT's own error check.
    if (std::find(gl_device_uuids.begin(), gl_device_uuids.end(), device_uuid) == gl_device_uuids.end()) continue;
    if (driver_uuid != gl_driver_uuid) {
      if (fallback == VK_NULL_HANDLE) {
        fallback = p;
        fallback_name = props.properties.deviceName;
      }
      continue;
    }
    m.physical = p;
    m.name = props.properties.deviceName;
    break;
  }
  if (m.physical == VK_NULL_HANDLE && fallback != VK_NULL_HANDLE) {
    m.physical = fallback;
    m.name = fallback_name;
  }
  if (m.physical == VK_NULL_HANDLE) {
    std::string gl_ids;
    for (const auto& u : gl_device_uuids) gl_ids += cat(gl_ids.empty() ? "" : ", ", hex(u));
    throw Unsupported(cat("gl_memory=vulkan: no Vulkan 1.1 device matches the OpenGL context (", string(GL_RENDERER),
                          ": device ", gl_ids, " driver ", hex(gl_driver_uuid), ") by device UUID (Vulkan: ",
                          seen.empty() ? "no devices" : seen, ")"));
  }

  std::uint32_t ext_count = 0;
  vk_check(vkEnumerateDeviceExtensionProperties(m.physical, nullptr, &ext_count, nullptr),
           "vkEnumerateDeviceExtensionProperties", m.name);
  std::vector<VkExtensionProperties> exts(ext_count);
  vk_check(vkEnumerateDeviceExtensionProperties(m.physical, nullptr, &ext_count, exts.data()),
           "vkEnumerateDeviceExtensionProperties", m.name);
  if (std::none_of(exts.begin(), exts.begin() + ext_count, [](const VkExtensionProperties& e) {
        return std::strcmp(e.extensionName, VK_KHR_EXTERNAL_MEMORY_FD_EXTENSION_NAME) == 0;
      }))
    throw Unsupported(cat("gl_memory=vulkan needs ", VK_KHR_EXTERNAL_MEMORY_FD_EXTENSION_NAME, ", which the Vulkan device ",
                          m.name, " does not offer"));

  // Can a storage buffer's memory be exported as an opaque fd, and only from a dedicated allocation?
  VkPhysicalDeviceExternalBufferInfo ebi{};
  ebi.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_EXTERNAL_BUFFER_INFO;
  ebi.usage = kUsage;
  ebi.handleType = VK_EXTERNAL_MEMORY_HANDLE_TYPE_OPAQUE_FD_BIT;
  VkExternalBufferProperties ebp{};
  ebp.sType = VK_STRUCTURE_TYPE_EXTERNAL_BUFFER_PROPERTIES;
  vkGetPhysicalDeviceExternalBufferProperties(m.physical, &ebi, &ebp);
  const VkExternalMemoryFeatureFlags features = ebp.externalMemoryProperties.externalMemoryFeatures;
  if (!(features & VK_EXTERNAL_MEMORY_FEATURE_EXPORTABLE_BIT))
    throw Unsupported(cat("gl_memory=vulkan: the Vulkan device ", m.name,
                          " cannot export storage buffer memory as an opaque fd"));
  m.dedicated_only = (features & VK_EXTERNAL_MEMORY_FEATURE_DEDICATED_ONLY_BIT) != 0;

  // A device only to allocate memory: one queue, which is never used.
  const float priority = 1.0f;
  VkDeviceQueueCreateInfo qci{};
  qci.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
  qci.queueFamilyIndex = 0;
  qci.queueCount = 1;
  qci.pQueuePriorities = &priority;
  const char* device_exts[] = {VK_KHR_EXTERNAL_MEMORY_FD_EXTENSION_NAME};
  VkDeviceCreateInfo dci{};
  dci.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
  dci.queueCreateInfoCount = 1;
  dci.pQueueCreateInfos = &qci;
  dci.enabledExtensionCount = 1;
  dci.ppEnabledExtensionNames = device_exts;
  vk_check(vkCreateDevice(m.physical, &dci, nullptr, &m.device), "vkCreateDevice", m.name);
  m.get_memory_fd = reinterpret_cast<PFN_vkGetMemoryFdKHR>(vkGetDeviceProcAddr(m.device, "vkGetMemoryFdKHR"));
  if (m.get_memory_fd == nullptr)
    throw Unsupported(cat("gl_memory=vulkan: vkGetDeviceProcAddr found no vkGetMemoryFdKHR on ", m.name));
  vkGetPhysicalDeviceMemoryProperties(m.physical, &m.memory_properties);
}

VulkanMemory::~VulkanMemory() = default;

std::size_t VulkanMemory::allocations() const { return impl_->allocations.size(); }

std::size_t VulkanMemory::dedicated_allocations() const {
  return static_cast<std::size_t>(std::count_if(impl_->allocations.begin(), impl_->allocations.end(),
                                                [](const Impl::Allocation& a) { return a.dedicated; }));
}

Buffer VulkanMemory::create_buffer(std::size_t bytes, const std::string& what) {
  Impl& m = *impl_;
  if (bytes == 0) throw Error(cat("gl_memory=vulkan: a buffer of 0 bytes (", what, ")"));
  m.allocations.emplace_back();
  Impl::Allocation& a = m.allocations.back();
  int fd = -1;
  GLuint buffer_name = 0;
  try {
    VkExternalMemoryBufferCreateInfo external{};
    external.sType = VK_STRUCTURE_TYPE_EXTERNAL_MEMORY_BUFFER_CREATE_INFO;
    external.handleTypes = VK_EXTERNAL_MEMORY_HANDLE_TYPE_OPAQUE_FD_BIT;
    VkBufferCreateInfo bci{};
    bci.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
    bci.pNext = &external;
    bci.size = bytes + kImportSlack;
    bci.usage = kUsage;
    bci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    vk_check(vkCreateBuffer(m.device, &bci, nullptr, &a.buffer), "vkCreateBuffer", cat(what, ", ", bytes, " bytes"));

    VkMemoryDedicatedRequirements dedicated{};
    dedicated.sType = VK_STRUCTURE_TYPE_MEMORY_DEDICATED_REQUIREMENTS;
    VkMemoryRequirements2 req{};
    req.sType = VK_STRUCTURE_TYPE_MEMORY_REQUIREMENTS_2;
    req.pNext = &dedicated;
    VkBufferMemoryRequirementsInfo2 rqi{};
    rqi.sType = VK_STRUCTURE_TYPE_BUFFER_MEMORY_REQUIREMENTS_INFO_2;
    rqi.buffer = a.buffer;
    vkGetBufferMemoryRequirements2(m.device, &rqi, &req);
    a.dedicated = dedicated.prefersDedicatedAllocation || dedicated.requiresDedicatedAllocation || m.dedicated_only ||
                  m.always_dedicated;

    // Device-local and not host-visible where the device has such a type: the placement of the
    // Vulkan backend's default (vk_memory=device).
    std::uint32_t type = UINT32_MAX;
    int best = -1;
    for (std::uint32_t t = 0; t < m.memory_properties.memoryTypeCount; ++t) {
      const VkMemoryPropertyFlags f = m.memory_properties.memoryTypes[t].propertyFlags;
      if (!(req.memoryRequirements.memoryTypeBits & (1u << t)) || !(f & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT)) continue;
      const int score = (f & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) ? 0 : 1;
      if (score > best) best = score, type = t;
    }
    if (type == UINT32_MAX)
      throw Unsupported(cat("gl_memory=vulkan: ", m.name, " offers no device-local memory type for an exportable buffer"));

    VkMemoryDedicatedAllocateInfo dedicated_info{};
    dedicated_info.sType = VK_STRUCTURE_TYPE_MEMORY_DEDICATED_ALLOCATE_INFO;
    dedicated_info.buffer = a.buffer;
    VkExportMemoryAllocateInfo export_info{};
    export_info.sType = VK_STRUCTURE_TYPE_EXPORT_MEMORY_ALLOCATE_INFO;
    export_info.pNext = a.dedicated ? &dedicated_info : nullptr;
    export_info.handleTypes = VK_EXTERNAL_MEMORY_HANDLE_TYPE_OPAQUE_FD_BIT;
    VkMemoryAllocateInfo mai{};
    mai.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
    mai.pNext = &export_info;
    mai.allocationSize = req.memoryRequirements.size;
    mai.memoryTypeIndex = type;
    vk_check(vkAllocateMemory(m.device, &mai, nullptr, &a.memory), "vkAllocateMemory",
             cat(what, ", ", mai.allocationSize, " bytes"));
    vk_check(vkBindBufferMemory(m.device, a.buffer, a.memory, 0), "vkBindBufferMemory", what);

    VkMemoryGetFdInfoKHR fdi{};
    fdi.sType = VK_STRUCTURE_TYPE_MEMORY_GET_FD_INFO_KHR;
    fdi.memory = a.memory;
    fdi.handleType = VK_EXTERNAL_MEMORY_HANDLE_TYPE_OPAQUE_FD_BIT;
    vk_check(m.get_memory_fd(m.device, &fdi, &fd), "vkGetMemoryFdKHR", what);

    // The GL side: a memory object of the whole allocation (dedicated, if it is), a buffer of
    // `bytes` at its start.
    glCreateMemoryObjectsEXT(1, &a.memory_object);
    if (a.dedicated) {
      const GLint yes = GL_TRUE;
      glMemoryObjectParameterivEXT(a.memory_object, GL_DEDICATED_MEMORY_OBJECT_EXT, &yes);
    }
    check(cat("glCreateMemoryObjectsEXT/glMemoryObjectParameterivEXT (", what, ")"));
    glImportMemoryFdEXT(a.memory_object, mai.allocationSize, GL_HANDLE_TYPE_OPAQUE_FD_EXT, fd);
    check(cat("glImportMemoryFdEXT (", what, ", ", mai.allocationSize, " bytes)"));
    fd = -1;  // a successful import owns the descriptor
    glCreateBuffers(1, &buffer_name);
    glNamedBufferStorageMemEXT(buffer_name, static_cast<GLsizeiptr>(bytes), a.memory_object, 0);
    check(cat("glNamedBufferStorageMemEXT (", what, ", ", bytes, " bytes)"));
    return Buffer(buffer_name);
  } catch (...) {
    if (buffer_name != 0) glDeleteBuffers(1, &buffer_name);
    if (fd >= 0) close(fd);
    if (a.memory_object != 0) glDeleteMemoryObjectsEXT(1, &a.memory_object);
    m.destroy(a);
    m.allocations.pop_back();
    throw;
  }
}

}  // namespace sph::gl
