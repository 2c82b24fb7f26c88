#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 1a of the continuity density with delta-SPH (DELTA_SPH): each particle's renormalised
// density gradient <grad rho>_i = L_i sum_j (rho_j - rho_i) grad_i W_ij V_j, with
// L_i = [sum_j (x_j - x_i) (x) grad_i W_ij V_j]^-1 and V_j = m / rho_j, the density of the last
// step (position.w). Exact for a linear density field, so the diffusive term of
// density_continuity.comp leaves a hydrostatic stratification alone. Where the matrix is near
// singular (neighbours on a line or fewer) the gradient is 0. The CPU reference's
// density_gradients() is the same sum. Neighbours: brute and brute_tiled loop over every
// particle from global memory (index order; dispatched one invocation a particle), grid over the
// rows of cells around, or the pruned search (GRID_PRUNE), on the cell-sorted copies; mirror
// walls add the images (common.glsl).
#include "common.glsl"

layout(std430, binding = 13) buffer DensityGradientBuffer { vec4 density_gradient[]; };

// CPU reference: kRenormalizationDet.
const float RENORMALIZATION_DET = 0.01;

// grad_i W_ij = -G(r) d / r with d = x_i - x_j: (x_j - x_i) (x) grad_i W_ij V_j = (G / r) V_j d d^T.
void add_pair(vec3 xi, float rho_i, vec3 xj, float rho_j, inout mat3 m, inout vec3 b) {
  const vec3 d = DIM == 2 ? vec3(xi.xy - xj.xy, 0.0) : xi - xj;
  const float r2 = dist2(d);
  if (r2 < P.h2 && r2 > 0.0) {
    const float r = sqrt(r2);
    const float gw = pressure_kernel_gradient(r) / r * (P.mass / rho_j);
    m += gw * outerProduct(d, d);
    b += (gw * (rho_i - rho_j)) * d;
  }
}

void add_neighbor(vec3 xi, float rho_i, vec4 xj, MirrorWalls walls, inout mat3 m, inout vec3 b) {
  add_pair(xi, rho_i, xj.xyz, xj.w, m, b);
  if (mirror_model() && walls.near != 0u)
    for (uint mask = 1u; mask < (1u << DIM); ++mask)
      if ((mask & ~walls.near) == 0u) add_pair(xi, rho_i, mirror_image(xj.xyz, mask, walls), xj.w, m, b);
}

void main() {
  const uint i = global_index();
  if (i >= P.n) return;
  const bool grid = NEIGHBOR_MODE == NEIGHBOR_GRID;
  const vec4 self = grid ? sorted_position[i] : position[i];
  const vec3 xi = self.xyz;
  const float rho_i = self.w;
  const MirrorWalls walls = mirror_walls(xi);
  mat3 m = mat3(0.0);
  vec3 b = vec3(0.0);
  if (grid && GRID_PRUNE) {
    const GridSearch g = grid_search(xi, walls);
    const uint rows = grid_rows(g);
    for (uint t = 0u; t < rows; ++t) {
      const RowCells r = grid_row_cells(g, t);
      for (uint k = 0u; k < r.pieces; ++k) {
        const uvec2 slots = row_piece(r, k);
        for (uint j = slots.x; j < slots.y; ++j) add_neighbor(xi, rho_i, sorted_position[j], walls, m, b);
      }
    }
  } else if (grid) {
    const CellSpan s = cells_around(cell_coords(xi));
    for (uint z = s.lo.z; z <= s.hi.z; ++z)
      for (uint y = s.lo.y; y <= s.hi.y; ++y) {
        const RowCells r = row_cells(y, z, s.lo.x, s.hi.x);
        for (uint k = 0u; k < r.pieces; ++k) {
          const uvec2 slots = row_piece(r, k);
          for (uint j = slots.x; j < slots.y; ++j) add_neighbor(xi, rho_i, sorted_position[j], walls, m, b);
        }
      }
  } else {
    for (uint j = 0; j < P.n; ++j) add_neighbor(xi, rho_i, position[j], walls, m, b);
  }
  if (DIM == 2) m[2][2] = 1.0;  // the z row is empty in 2D; b.z = 0 keeps the gradient's z at 0
  const float trace = (m[0][0] + m[1][1] + (DIM == 3 ? m[2][2] : 0.0)) / float(DIM);
  const float det = determinant(m);
  const float scale = DIM == 2 ? trace * trace : trace * trace * trace;
  vec3 g = vec3(0.0);
  if (trace > 0.0 && det > RENORMALIZATION_DET * scale) g = inverse(m) * b;
  density_gradient[i] = vec4(g, 0.0);
}
