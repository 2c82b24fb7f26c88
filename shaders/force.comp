#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
// Pass 2: pressure (symmetric spiky gradient form), viscosity (Laplacian form) and gravity.
// Coincident particles (r = 0) have no direction: their pair's pressure force is zero.
// brute skips j == i as the paper does. brute_tiled and grid do not test it: the self pair adds
// exactly nothing (r = 0 gives no pressure term, and v_i - v_i = 0 no viscous term), so the
// sums are those of brute. Without viscosity no neighbour velocity is read (HAS_VISCOSITY).
#include "common.glsl"

// The pair body (a square root and two divisions) is a real branch, never if-converted
// ([[dont_flatten]]): in the brute modes nearly every pair is out of range, and a warp whose
// lanes all miss must skip it rather than compute and discard it.

// brute_tiled staging, both dimensions in 32 bytes a particle; the distance test reads only
// tile_a (its .xy in 2D), the rest is read for the few pairs in range.
//   2D: tile_a = (x, y, vx, vy), tile_b = (p, rho, -, -)
//   3D: tile_a = (x, y, z, p),   tile_b = (vx, vy, vz, rho)
shared vec4 tile_a[gl_WorkGroupSize.x];
shared vec4 tile_b[gl_WorkGroupSize.x];

// One pair in range (r2 < h^2), d = x_i - x_j.
void add_pair(vec3 d, float r2, vec3 vi, float pi, float pj, float rho_j, vec3 vj, inout vec3 fp, inout vec3 fv) {
  const float r = sqrt(r2);
  const float q = P.h - r;
  if (r > 0.0) fp += (P.mass * (pi + pj) / (2.0 * rho_j) * P.spiky_grad * q * q / r) * d;
  if (HAS_VISCOSITY) fv += (P.mass / rho_j * P.visc_lap * q) * (vj - vi);
}

void add_tile_pair(vec3 xi, vec3 vi, float pi, uint k, inout vec3 fp, inout vec3 fv) {
  const vec4 a = tile_a[k];
  const vec3 d = DIM == 2 ? vec3(xi.xy - a.xy, 0.0) : xi - a.xyz;
  const float r2 = dist2(d);
  [[dont_flatten]] if (r2 < P.h2) {
    const vec4 b = tile_b[k];
    if (DIM == 2)
      add_pair(d, r2, vi, pi, b.x, b.y, vec3(a.zw, 0.0), fp, fv);
    else
      add_pair(d, r2, vi, pi, a.w, b.w, b.xyz, fp, fv);
  }
}

void main() {
  const uint i = global_index();
  const bool in_range = i < P.n;
  vec3 fp = vec3(0.0);
  vec3 fv = vec3(0.0);
  float rho_i = 0.0;

  if (NEIGHBOR_MODE == NEIGHBOR_BRUTE_TILED) {
    const vec3 xi = in_range ? position[i].xyz : vec3(0.0);
    const vec3 vi = in_range && HAS_VISCOSITY ? velocity[i].xyz : vec3(0.0);
    const float pi = in_range ? pressure[i] : 0.0;
    const uint lane = gl_LocalInvocationID.x;
    const uint tile = gl_WorkGroupSize.x;
    for (uint base = 0; base < P.n; base += tile) {
      const uint j = base + lane;
      if (j < P.n) {
        const vec3 xj = position[j].xyz;
        const vec3 vj = HAS_VISCOSITY ? velocity[j].xyz : vec3(0.0);
        if (DIM == 2) {
          tile_a[lane] = vec4(xj.xy, vj.xy);
          tile_b[lane] = vec4(pressure[j], density[j], 0.0, 0.0);
        } else {
          tile_a[lane] = vec4(xj, pressure[j]);
          tile_b[lane] = vec4(vj, density[j]);
        }
      }
      barrier();
      if (base + tile <= P.n && tile % 4 == 0) {
        for (uint k = 0; k < tile; k += 4) {  // see density_pressure.comp
          add_tile_pair(xi, vi, pi, k, fp, fv);
          add_tile_pair(xi, vi, pi, k + 1, fp, fv);
          add_tile_pair(xi, vi, pi, k + 2, fp, fv);
          add_tile_pair(xi, vi, pi, k + 3, fp, fv);
        }
      } else {
        const uint count = min(tile, P.n - base);
        for (uint k = 0; k < count; ++k) add_tile_pair(xi, vi, pi, k, fp, fv);
      }
      barrier();
    }
    if (!in_range) return;
    rho_i = density[i];
  } else if (NEIGHBOR_MODE == NEIGHBOR_GRID) {
    if (!in_range) return;
    const vec3 xi = sorted_position[i].xyz;
    const vec3 vi = HAS_VISCOSITY ? sorted_velocity[i].xyz : vec3(0.0);
    const float pi = pressure[i];
    const CellSpan s = cells_around(cell_coords(xi));
    for (uint z = s.lo.z; z <= s.hi.z; ++z)
      for (uint y = s.lo.y; y <= s.hi.y; ++y) {
        const uint row = (z * P.grid_dims.y + y) * P.grid_dims.x;
        const uint end = cell_scan[row + s.hi.x + 1u];
        for (uint j = cell_scan[row + s.lo.x]; j < end; ++j) {
          const vec3 d = xi - sorted_position[j].xyz;
          const float r2 = dist2(d);
          // The neighbour's other data is loaded only for pairs in range.
          [[dont_flatten]] if (r2 < P.h2)
            add_pair(d, r2, vi, pi, pressure[j], density[j], HAS_VISCOSITY ? sorted_velocity[j].xyz : vec3(0.0), fp,
                     fv);
        }
      }
    rho_i = density[i];
  } else {
    const vec3 xi = in_range ? position[i].xyz : vec3(0.0);
    const vec3 vi = in_range && HAS_VISCOSITY ? velocity[i].xyz : vec3(0.0);
    const float pi = in_range ? pressure[i] : 0.0;
    for (uint j = 0; j < P.n; ++j) {
      if (j == i) continue;
      const vec3 d = xi - position[j].xyz;
      const float r2 = dist2(d);
      [[dont_flatten]] if (r2 < P.h2)
        add_pair(d, r2, vi, pi, pressure[j], density[j], HAS_VISCOSITY ? velocity[j].xyz : vec3(0.0), fp, fv);
    }
    if (!in_range) return;
    rho_i = density[i];
  }
  vec3 f = fp;
  if (HAS_VISCOSITY) f += P.viscosity * fv;
  if (HAS_GRAVITY) f += rho_i * P.gravity.xyz;
  force[i] = vec4(f, 0.0);
}
