#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 3: semi-implicit Euler (a = F / rho; v += dt a; x += dt v), then the walls.
// grid: reads the sorted copies and writes the primary state in this step's sorted order, with
// the permutation (particle_id), so the next step's sort starts from nearly sorted data.
#include "common.glsl"

void main() {
  const uint i = global_index();
  if (i >= P.n) return;
  const bool grid = NEIGHBOR_MODE == NEIGHBOR_GRID;
  vec3 x = grid ? sorted_position[i].xyz : position[i].xyz;
  vec3 v = grid ? sorted_velocity[i].xyz : velocity[i].xyz;
  v += P.dt * (force[i].xyz / density[i]);
  x += P.dt * v;

  if (WALL_MODEL == WALL_PAPER_ONE_WALL) {
    // The paper's if / else-if chain: at most one wall per step, in the order x<, x>, y<, y>, z<, z>.
    for (uint a = 0; a < DIM; ++a) {
      if (x[a] < P.box_min[a]) {
        x[a] = P.box_min[a];
        v[a] *= -P.wall_damping;
        break;
      }
      if (x[a] > P.box_max[a]) {
        x[a] = P.box_max[a];
        v[a] *= -P.wall_damping;
        break;
      }
    }
  } else {
    for (uint a = 0; a < DIM; ++a) {
      if (x[a] < P.box_min[a]) {
        x[a] = P.box_min[a];
        v[a] *= -P.wall_damping;
      } else if (x[a] > P.box_max[a]) {
        x[a] = P.box_max[a];
        v[a] *= -P.wall_damping;
      }
    }
  }
  position[i] = vec4(x, 0.0);
  velocity[i] = vec4(v, 0.0);
  if (grid) particle_id[i] = sorted_id[i];
}
