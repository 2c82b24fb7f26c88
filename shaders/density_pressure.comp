#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 1: density by the poly6 sum over neighbours (self included), then the equation of state.
#include "common.glsl"

shared vec4 tile[gl_WorkGroupSize.x];

void main() {
  const uint i = global_index();
  const bool in_range = i < P.n;
  const vec3 xi = in_range ? position[i].xyz : vec3(0.0);
  float sum = 0.0;  // sum of (h^2 - r^2)^3

  if (NEIGHBOR_MODE == NEIGHBOR_BRUTE_TILED) {
    // Every invocation of the group takes part in the loads and barriers, in_range or not.
    for (uint base = 0; base < P.n; base += gl_WorkGroupSize.x) {
      const uint j = base + gl_LocalInvocationID.x;
      if (j < P.n) tile[gl_LocalInvocationID.x] = position[j];
      barrier();
      const uint count = min(gl_WorkGroupSize.x, P.n - base);
      for (uint k = 0; k < count; ++k) {
        const float r2 = dist2(xi - tile[k].xyz);
        if (r2 < P.h2) {
          const float w = P.h2 - r2;
          sum += w * w * w;
        }
      }
      barrier();
    }
  } else {
    for (uint j = 0; j < P.n; ++j) {
      const float r2 = dist2(xi - position[j].xyz);
      if (r2 < P.h2) {
        const float w = P.h2 - r2;
        sum += w * w * w;
      }
    }
  }
  if (!in_range) return;
  const float rho = P.mass * P.poly6 * sum;
  float p = P.stiffness * (rho - P.rest_density);
  if (CLAMP_PRESSURE) p = max(p, 0.0);
  density[i] = rho;
  pressure[i] = p;
}
