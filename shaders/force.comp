#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 2: pressure (symmetric spiky gradient form), viscosity (Laplacian form) and gravity.
// Coincident particles (r = 0) have no direction: their pair's pressure force is zero.
#include "common.glsl"

shared vec4 tile_a[gl_WorkGroupSize.x];  // position.xyz, pressure
shared vec4 tile_b[gl_WorkGroupSize.x];  // velocity.xyz, density

void accumulate(vec3 xi, vec3 vi, float pi, vec4 a, vec4 b, inout vec3 fp, inout vec3 fv) {
  const vec3 d = xi - a.xyz;
  const float r2 = dist2(d);
  if (r2 < P.h2) {
    const float r = sqrt(r2);
    const float q = P.h - r;
    const float rho_j = b.w;
    if (r > 0.0) fp += (P.mass * (pi + a.w) / (2.0 * rho_j) * P.spiky_grad * q * q / r) * d;
    if (HAS_VISCOSITY) fv += (P.mass / rho_j * P.visc_lap * q) * (b.xyz - vi);
  }
}

void main() {
  const uint i = global_index();
  const bool in_range = i < P.n;
  const vec3 xi = in_range ? position[i].xyz : vec3(0.0);
  const vec3 vi = in_range ? velocity[i].xyz : vec3(0.0);
  const float pi = in_range ? pressure[i] : 0.0;
  vec3 fp = vec3(0.0);
  vec3 fv = vec3(0.0);

  if (NEIGHBOR_MODE == NEIGHBOR_BRUTE_TILED) {
    for (uint base = 0; base < P.n; base += gl_WorkGroupSize.x) {
      const uint j = base + gl_LocalInvocationID.x;
      if (j < P.n) {
        tile_a[gl_LocalInvocationID.x] = vec4(position[j].xyz, pressure[j]);
        tile_b[gl_LocalInvocationID.x] = vec4(HAS_VISCOSITY ? velocity[j].xyz : vec3(0.0), density[j]);
      }
      barrier();
      const uint count = min(gl_WorkGroupSize.x, P.n - base);
      for (uint k = 0; k < count; ++k)
        if (base + k != i) accumulate(xi, vi, pi, tile_a[k], tile_b[k], fp, fv);
      barrier();
    }
  } else {
    for (uint j = 0; j < P.n; ++j) {
      if (j == i) continue;
      const vec4 a = vec4(position[j].xyz, pressure[j]);
      const vec4 b = vec4(HAS_VISCOSITY ? velocity[j].xyz : vec3(0.0), density[j]);
      accumulate(xi, vi, pi, a, b, fp, fv);
    }
  }
  if (!in_range) return;
  vec3 f = fp;
  if (HAS_VISCOSITY) f += P.viscosity * fv;
  if (HAS_GRAVITY) f += density[i] * P.gravity.xyz;
  force[i] = vec4(f, 0.0);
}
