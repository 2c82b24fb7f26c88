#include "backend_opengl/gl_device.hpp"

#include <algorithm>
#include <string_view>

#include "backend_opengl/gl.hpp"
#include "backend_opengl/gl_error.hpp"
#include "backend_opengl/gl_loader.hpp"
#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::gl {

namespace {

std::uint32_t get_uint(GLenum name) {
  GLint v = 0;
  glGetIntegerv(name, &v);
  return static_cast<std::uint32_t>(std::max(v, 0));
}

std::uint32_t get_uint_indexed(GLenum name, GLuint index) {
  GLint v = 0;
  glGetIntegeri_v(name, index, &v);
  return static_cast<std::uint32_t>(std::max(v, 0));
}

// GL_VERSION is "<number> <vendor-specific>": "4.5 (Core Profile) Mesa 22.3.6", "4.6.0 NVIDIA 580.65.06".
std::string driver_version(const std::string& gl_version) {
  std::string rest = gl_version.substr(std::min(gl_version.find(' '), gl_version.size()));
  for (std::string_view noise : {" (Core Profile)", " (Compatibility Profile)"})
    if (auto at = rest.find(noise); at != std::string::npos) rest.erase(at, noise.size());
  while (!rest.empty() && rest.front() == ' ') rest.erase(rest.begin());
  return rest.empty() ? gl_version : rest;
}

}  // namespace

DeviceInfo describe_current_context(const std::string& platform, bool software_device) {
  DeviceInfo d;
  d.api = "opengl";
  d.api_version = string(GL_VERSION);
  d.device = string(GL_RENDERER);
  const std::string vendor = string(GL_VENDOR);
  d.driver = cat(driver_version(d.api_version), " (", vendor, "; ", platform, ")");
  const std::string renderer = lower(d.device);
  d.software = software_device || renderer.find("llvmpipe") != std::string::npos ||
               renderer.find("softpipe") != std::string::npos || renderer.find("swrast") != std::string::npos;

  DeviceLimits& l = d.limits;
  l.max_workgroup_size_x = get_uint_indexed(GL_MAX_COMPUTE_WORK_GROUP_SIZE, 0);
  l.max_workgroup_invocations = get_uint(GL_MAX_COMPUTE_WORK_GROUP_INVOCATIONS);
  for (GLuint i = 0; i < 3; ++i) l.max_workgroup_count[i] = get_uint_indexed(GL_MAX_COMPUTE_WORK_GROUP_COUNT, i);
  GLint64 block = 0;
  glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &block);
  l.max_storage_buffer_bytes = static_cast<std::uint64_t>(std::max<GLint64>(block, 0));
  l.max_shared_memory_bytes = get_uint(GL_MAX_COMPUTE_SHARED_MEMORY_SIZE);
  l.max_storage_blocks_per_kernel = get_uint(GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS);
  check("glGetIntegerv/glGetIntegeri_v (compute limits)");
  if (has_extension("GL_NVX_gpu_memory_info")) {
    l.device_memory_bytes = std::uint64_t{get_uint(GL_GPU_MEMORY_INFO_TOTAL_AVAILABLE_MEMORY_NVX)} * 1024;  // in KiB
    check("glGetIntegerv(GL_GPU_MEMORY_INFO_TOTAL_AVAILABLE_MEMORY_NVX)");
  }
  return d;
}

Features query_features() {
  Features f;
  f.version = context_version();
  f.gl_spirv = has_extension("GL_ARB_gl_spirv");
  f.compute = has_extension("GL_ARB_compute_shader") || f.version >= 43;
  GLint bits = 0;
  glGetQueryiv(GL_TIMESTAMP, GL_QUERY_COUNTER_BITS, &bits);
  f.timestamp_bits = bits;
  GLint flags = 0;
  glGetIntegerv(GL_CONTEXT_FLAGS, &flags);
  f.debug_context = (flags & GL_CONTEXT_FLAG_DEBUG_BIT) != 0;
  check("glGetQueryiv(GL_TIMESTAMP, GL_QUERY_COUNTER_BITS)/glGetIntegerv(GL_CONTEXT_FLAGS)");
  return f;
}

void require_features(const Features& f, const DeviceInfo& d) {
  if (!f.gl_spirv)
    throw Unsupported(cat("OpenGL device '", d.device, "' (", d.api_version,
                          ") lacks GL_ARB_gl_spirv, which the opengl backend needs to load its SPIR-V kernels"));
  if (!f.compute)
    throw Unsupported(cat("OpenGL device '", d.device, "' (", d.api_version,
                          ") has no compute shaders (GL_ARB_compute_shader)"));
}

}  // namespace sph::gl
