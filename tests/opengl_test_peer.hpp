#pragma once
// The tests' access to the OpenGL backend's insides (a friend of OpenGLBackend): planted debug
// messages and GL errors, guard regions and planted damage to them, a planted hang and the
// viewer's back buffer, none of which the production class offers.
#include <chrono>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "backend_opengl/gl.hpp"
#include "backend_opengl/gl_error.hpp"
#include "backend_opengl/gl_vulkan_memory.hpp"
#include "backend_opengl/opengl_backend.hpp"
#include "core/error.hpp"

namespace sph {

class OpenGLBackendTestPeer {
 public:
  explicit OpenGLBackendTestPeer(OpenGLBackend& backend) : backend_(backend) {}

  // The compute programs kept across loads (OpenGLBackend::programs_).
  std::size_t kept_programs() const { return backend_.programs_.size(); }

  // Proofs that the KHR_debug path is live: a message inserted through glDebugMessageInsert
  // (error type, high severity), and a deliberately invalid GL call whose error the driver
  // itself reports.
  void plant_debug_message(const std::string& text) {
    backend_.context_->make_current();
    glDebugMessageInsert(GL_DEBUG_SOURCE_APPLICATION, GL_DEBUG_TYPE_ERROR, 0x5e4, GL_DEBUG_SEVERITY_HIGH,
                         static_cast<GLsizei>(text.size()), text.c_str());
    gl::check("glDebugMessageInsert");
  }
  void plant_gl_error() {
    backend_.context_->make_current();
    GLint bindings = 0;
    glGetIntegerv(GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS, &bindings);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, static_cast<GLuint>(bindings), 0);  // one past the last: GL_INVALID_VALUE
    while (glGetError() != GL_NO_ERROR) {
    }
  }

  // Before load: guard regions of `bytes` after every storage buffer, bound with it and filled
  // with kernels::kGuardWord; corrupted_guard_bytes() counts the bytes of them that changed since.
  void plant_guards(std::uint32_t bytes) { backend_.guard_bytes_ = bytes; }
  // Before load: gl_clear=compute dispatches at most `groups` work groups, so that a small buffer
  // already needs the kernel's stride loop.
  void cap_clear_groups(std::uint64_t groups) { backend_.clear_group_cap_ = groups; }
  std::uint64_t corrupted_guard_bytes() { return backend_.corrupted_guard_bytes(); }
  // gl_memory=vulkan: how many storage buffers of the load are on Vulkan allocations, and how
  // many of those allocations are dedicated (both 0 under gl_memory=gl).
  // Before load: gl_memory=vulkan makes a dedicated allocation for every buffer (lavapipe neither
  // prefers nor requires one, so that path would not run here otherwise).
  void always_dedicated(bool on) { backend_.always_dedicated_ = on; }
  std::size_t storage_buffers() const { return backend_.buffers_.size(); }
  std::size_t vulkan_allocations() const { return backend_.vulkan_memory_ ? backend_.vulkan_memory_->allocations() : 0; }
  std::size_t dedicated_vulkan_allocations() const {
    return backend_.vulkan_memory_ ? backend_.vulkan_memory_->dedicated_allocations() : 0;
  }
  // Overwrites the first 4 guard bytes of the first storage buffer with zeros (none of the
  // pattern's bytes is zero), so a test can prove corrupted_guard_bytes() sees damage.
  void corrupt_guard() {
    if (backend_.guard_bytes_ < 4 || backend_.buffers_.empty())
      throw Error("corrupt_guard needs a load with guard regions of at least 4 bytes");
    backend_.context_->make_current();
    const auto& first = backend_.buffers_.front();
    const std::uint32_t zero = 0;
    glClearNamedBufferSubData(first.buffer.get(), GL_R32UI, static_cast<GLintptr>(first.layout.bytes), 4,
                              GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    gl::check("glClearNamedBufferSubData (corrupting a guard word on purpose)");
  }

  // The next batch's waits see a device that completes nothing (the fence and the milestones
  // stay unsignalled as far as the wait can tell), and the no-progress timeout is `timeout`
  // instead of a minute: the hung-device path, on a healthy device.
  void hang_next_batch(std::chrono::milliseconds timeout) { backend_.hang_next_batch_ = timeout; }

  // The window's back buffer after draw_to_window (before the swap), RGBA, rows top to bottom,
  // so a test can check what the viewer shows.
  Image window_image(std::uint32_t width, std::uint32_t height) {
    backend_.context_->make_current();
    Image image;
    image.width = width;
    image.height = height;
    const std::size_t row = std::size_t{width} * 4;
    std::vector<std::uint8_t> bottom_up(row * height);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    glReadBuffer(GL_BACK);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, static_cast<GLsizei>(width), static_cast<GLsizei>(height), GL_RGBA, GL_UNSIGNED_BYTE,
                 bottom_up.data());
    gl::check("glReadPixels (the window's back buffer)");
    image.rgba.resize(bottom_up.size());
    for (std::uint32_t y = 0; y < height; ++y)  // a window's rows start at its bottom
      std::memcpy(image.rgba.data() + row * y, bottom_up.data() + row * (height - 1 - y), row);
    return image;
  }

 private:
  OpenGLBackend& backend_;
};

}  // namespace sph
