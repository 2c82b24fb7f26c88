#pragma once
// What the current context is and offers: DeviceInfo (strings, limits) and the features the
// backend needs (GL_ARB_gl_spirv, compute shaders) or uses (timestamp queries, debug context).
#include <string>

#include "core/backend.hpp"

namespace sph::gl {

struct Features {
  bool gl_spirv = false;       // GL_ARB_gl_spirv listed
  bool compute = false;        // GL_ARB_compute_shader listed, or a 4.3+ context
  int timestamp_bits = 0;      // GL_QUERY_COUNTER_BITS of GL_TIMESTAMP (0: no GPU timer)
  bool debug_context = false;  // GL_CONTEXT_FLAG_DEBUG_BIT
  int version = 0;             // 45, 46
};

// Both need a current context with entry points loaded.
DeviceInfo describe_current_context(const std::string& platform, bool software_device);
Features query_features();

// Throws sph::Unsupported naming the missing extension and the device.
void require_features(const Features& features, const DeviceInfo& device);

}  // namespace sph::gl
