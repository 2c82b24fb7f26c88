#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 3: semi-implicit Euler (a = F / rho; v += dt a; x += dt v), then the walls.
// grid: reads the sorted copies and writes the primary state in this step's sorted order, with
// the permutation (particle_id), so the next step's sort starts from nearly sorted data.
#include "common.glsl"

vec3 damped_velocity(vec3 v);

void main() {
  const uint i = global_index();
  if (i >= P.n) return;
  const bool grid = NEIGHBOR_MODE == NEIGHBOR_GRID;
  vec3 x = grid ? sorted_position[i].xyz : position[i].xyz;
  const vec4 v_in = grid ? sorted_velocity[i] : velocity[i];
  // The velocity damping (HAS_VELOCITY_DAMPING): v - dt rate v before the step's acceleration,
  // so v += dt (a - rate v) as the CPU reference.
  vec3 v = HAS_VELOCITY_DAMPING ? damped_velocity(v_in.xyz) : v_in.xyz;
  const vec3 x_old = x;
  v += P.dt * (force[i].xyz / density[i]);
  x += P.dt * v;

  // The gate (HAS_GATE): steps taken, counted in velocity.w, give the time at this step's end.
  // The gravity ramp (force.comp) reads the same count. The grid's scatter copies velocity.w
  // with the rest of the vec4 into sorted_velocity, so the count follows its particle.
  // (Two selects, not HAS_GATE || HAS_GRAVITY_RAMP: spirv-opt leaves a LogicalOr of frozen spec
  // constants unfolded, and the off path would no longer be the program it was.)
  const float steps = HAS_GATE ? v_in.w + 1.0 : (HAS_GRAVITY_RAMP ? v_in.w + 1.0 : 0.0);
  if (HAS_GATE && x_old.x <= P.gate_x && x.x > P.gate_x && x.y > P.box_min.y + P.gate_speed * (steps * P.dt)) {
    x.x = P.gate_x;
    v.x *= -P.wall_damping;
  }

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
  // The continuity density rides along in position.w (this step's, density_continuity.comp).
  position[i] = vec4(x, CONTINUITY ? density[i] : 0.0);
  velocity[i] = vec4(v, steps);
  if (grid) particle_id[i] = sorted_id[i];
}

// The velocity damping's v - dt rate v, the rate in box_min's otherwise unused w. Defined after
// main, so that with the damping off the specialised module is the one before it existed
// (scripts/check_spec_off.sh: the order in which functions declare types is in the module).
vec3 damped_velocity(vec3 v) { return v - (P.dt * P.box_min.w) * v; }
