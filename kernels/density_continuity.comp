#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 1 of the continuity density (CONTINUITY; replaces density_pressure.comp): the density of
// the last step (position.w) advanced by dt times its rate at the current positions and
// velocities,
//   d rho_i / dt = sum_j m (v_i - v_j) . grad_i W_ij
//                + delta (h / 2) c0 sum_j psi_ij . grad_i W_ij V_j           (DELTA_SPH)
//   psi_ij = 2 (rho_j - rho_i) (x_j - x_i) / |x_j - x_i|^2 - (<grad rho>_i + <grad rho>_j),
// with the pressure force's gradient kernel and the renormalised gradients of
// density_gradient.comp; then the equation of state. Coincident pairs add nothing (no
// direction). Mirror images carry their particle's density and gradient (reflected) and the
// kinematic image velocity (normal component reversed) under either mirror model, so that the
// rate is the exact time derivative of the images' kernel terms. The CPU reference's
// density_rates() is the same sum. Neighbour loops as in density_gradient.comp.
#include "common.glsl"

layout(std430, binding = 13) buffer DensityGradientBuffer { vec4 density_gradient[]; };

void add_pair(vec3 xi, vec3 vi, float rho_i, vec3 gi, vec3 xj, vec3 vj, float rho_j, vec3 gj,
              inout float continuity, inout float diffusion) {
  const vec3 d = DIM == 2 ? vec3(xi.xy - xj.xy, 0.0) : xi - xj;
  const float r2 = dist2(d);
  if (r2 < P.h2 && r2 > 0.0) {
    const float r = sqrt(r2);
    const float gw = pressure_kernel_gradient(r) / r;
    continuity -= P.mass * gw * dot(vi - vj, d);
    if (DELTA_SPH) diffusion += (P.mass / rho_j) * gw * (2.0 * (rho_j - rho_i) + dot(gi + gj, d));
  }
}

void add_neighbor(vec3 xi, vec3 vi, float rho_i, vec3 gi, uint j, MirrorWalls walls, inout float continuity,
                  inout float diffusion) {
  const bool grid = NEIGHBOR_MODE == NEIGHBOR_GRID;
  const vec4 xj = grid ? sorted_position[j] : position[j];
  const vec3 vj = grid ? sorted_velocity[j].xyz : velocity[j].xyz;
  const vec3 gj = DELTA_SPH ? density_gradient[j].xyz : vec3(0.0);
  add_pair(xi, vi, rho_i, gi, xj.xyz, vj, xj.w, gj, continuity, diffusion);
  if (mirror_model() && walls.near != 0u)
    for (uint mask = 1u; mask < (1u << DIM); ++mask) {
      if ((mask & ~walls.near) != 0u) continue;
      vec3 sign = vec3(1.0);
      for (uint a = 0; a < DIM; ++a)
        if ((mask & (1u << a)) != 0u) sign[a] = -1.0;
      add_pair(xi, vi, rho_i, gi, mirror_image(xj.xyz, mask, walls), sign * vj, xj.w, sign * gj, continuity, diffusion);
    }
}

void main() {
  const uint i = global_index();
  if (i >= P.n) return;
  const bool grid = NEIGHBOR_MODE == NEIGHBOR_GRID;
  const vec4 self = grid ? sorted_position[i] : position[i];
  const vec3 xi = self.xyz;
  const float rho_i = self.w;
  const vec3 vi = grid ? sorted_velocity[i].xyz : velocity[i].xyz;
  const vec3 gi = DELTA_SPH ? density_gradient[i].xyz : vec3(0.0);
  const MirrorWalls walls = mirror_walls(xi);
  float continuity = 0.0;
  float diffusion = 0.0;
  if (grid && GRID_PRUNE) {
    const GridSearch g = grid_search(xi, walls);
    const uint rows = grid_rows(g);
    for (uint t = 0u; t < rows; ++t) {
      const RowCells r = grid_row_cells(g, t);
      for (uint k = 0u; k < r.pieces; ++k) {
        const uvec2 slots = row_piece(r, k);
        for (uint j = slots.x; j < slots.y; ++j) add_neighbor(xi, vi, rho_i, gi, j, walls, continuity, diffusion);
      }
    }
  } else if (grid) {
    const CellSpan s = cells_around(cell_coords(xi));
    for (uint z = s.lo.z; z <= s.hi.z; ++z)
      for (uint y = s.lo.y; y <= s.hi.y; ++y) {
        const RowCells r = row_cells(y, z, s.lo.x, s.hi.x);
        for (uint k = 0u; k < r.pieces; ++k) {
          const uvec2 slots = row_piece(r, k);
          for (uint j = slots.x; j < slots.y; ++j) add_neighbor(xi, vi, rho_i, gi, j, walls, continuity, diffusion);
        }
      }
  } else {
    for (uint j = 0; j < P.n; ++j) add_neighbor(xi, vi, rho_i, gi, j, walls, continuity, diffusion);
  }
  float rate = continuity;
  if (DELTA_SPH) rate += delta_diffusion() * diffusion;
  const float rho = rho_i + P.dt * rate;
  float p = P.stiffness * (rho - P.rest_density);
  if (CLAMP_PRESSURE) p = max(p, 0.0);
  density[i] = rho;
  pressure[i] = p;
}
