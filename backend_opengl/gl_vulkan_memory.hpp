#pragma once
// gl_memory=vulkan, a diagnostic: GL buffer objects whose storage is memory that Vulkan allocated
// (device-local, on the physical device of the GL context), exported as an opaque fd and imported
// through GL_EXT_memory_object(_fd). The GL program then runs unchanged on memory placed the way
// the Vulkan backend places its own, so a difference in streaming rate between gl_memory=gl and
// gl_memory=vulkan is the GL driver's buffer allocation (page size, placement), not GL's
// execution of the kernels.
//
// This file has its own small Vulkan instance and device (only to allocate and export memory; no
// queue is used); it shares nothing with backend_vulkan, so the backends stay independent.
#include <cstddef>
#include <memory>
#include <string>

#include "backend_opengl/gl_objects.hpp"

namespace sph::gl {

class VulkanMemory {
 public:
  // Opens Vulkan on the physical device of the current GL context: one whose deviceUUID is one of
  // the context's GL_DEVICE_UUID_EXT, preferring one whose driverUUID is also its
  // GL_DRIVER_UUID_EXT (the rule of EXT_external_objects for sharing memory; an import that
  // cannot work fails in its own GL error check). Throws sph::Unsupported in one line when
  // the context lacks GL_EXT_memory_object(_fd), Vulkan has no such device, or the device lacks
  // VK_KHR_external_memory_fd or exportable device-local memory for storage buffers.
  // `always_dedicated`: a dedicated allocation for every buffer even where the driver neither
  // prefers nor requires one (the tests' way to run that path on a driver that never asks).
  explicit VulkanMemory(bool always_dedicated = false);
  // Deletes the GL memory objects (the context must be current), then the Vulkan buffers, their
  // memory, the device and the instance. Every buffer create_buffer returned must be deleted first.
  ~VulkanMemory();
  VulkanMemory(const VulkanMemory&) = delete;
  VulkanMemory& operator=(const VulkanMemory&) = delete;

  // A GL buffer of `bytes` (> 0) whose storage is a new device-local Vulkan allocation of its own
  // (dedicated where the driver prefers or requires it), imported into a GL memory object that
  // this object keeps. The storage is immutable and its contents undefined: fill it with
  // glCopyNamedBufferSubData or a dispatch. Leaves nothing behind when it throws.
  Buffer create_buffer(std::size_t bytes, const std::string& what);

  // How many of the allocations so far were dedicated, and how many there are.
  std::size_t dedicated_allocations() const;
  std::size_t allocations() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sph::gl
