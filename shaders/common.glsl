// Shared by every kernel: specialization constants, the parameter block, the particle buffers,
// the smoothing kernels and the dispatch index. Compiled into SPIR-V 1.0 that Vulkan 1.0 and
// OpenGL 4.5 (GL_ARB_gl_spirv) both accept; no push constants (GL has none).

// Work-group size is specialization constant 0: a work-group sweep never recompiles.
layout(local_size_x_id = 0) in;

// Scene features: the driver folds them, so what a scene does not use is not in the kernel.
layout(constant_id = 1) const uint DIM = 2;               // 2 or 3
layout(constant_id = 2) const bool HAS_GRAVITY = true;
layout(constant_id = 3) const bool HAS_VISCOSITY = true;  // false: neighbour velocities never read
layout(constant_id = 4) const bool CLAMP_PRESSURE = true; // p = max(p, 0)
layout(constant_id = 5) const uint WALL_MODEL = 0;        // 0 paper_one_wall, 1 clamp_all
layout(constant_id = 6) const uint NEIGHBOR_MODE = 0;     // 0 brute, 1 brute_tiled, 2 grid

const uint WALL_PAPER_ONE_WALL = 0;
const uint WALL_CLAMP_ALL = 1;
const uint NEIGHBOR_BRUTE = 0;
const uint NEIGHBOR_BRUTE_TILED = 1;
const uint NEIGHBOR_GRID = 2;

// Mirrored by sph::kernels::Params (static_asserts on every offset).
layout(std140, binding = 0) uniform Params {
  vec4 gravity;       // xyz
  vec4 box_min;       // xyz
  vec4 box_max;       // xyz
  vec4 cell_inv;      // grid: 1 / cell width per axis
  uvec4 grid_dims;    // grid: cells per axis, w = total cells
  float h;
  float h2;
  float mass;
  float rest_density;
  float stiffness;
  float viscosity;
  float dt;
  float wall_damping;
  float poly6;        // W_poly6(r) = poly6 (h^2 - r^2)^3
  float spiky_grad;   // grad W_spiky(r) = -spiky_grad (h - r)^2 r_hat
  float visc_lap;     // lap W_visc(r) = visc_lap (h - r)
  float pad0;
  uint n;             // particle count
  uint pad1;
  uint pad2;
  uint pad3;
} P;

layout(std430, binding = 1) buffer PositionBuffer { vec4 position[]; };
layout(std430, binding = 2) buffer VelocityBuffer { vec4 velocity[]; };
layout(std430, binding = 3) buffer ForceBuffer { vec4 force[]; };
layout(std430, binding = 4) buffer DensityBuffer { float density[]; };
layout(std430, binding = 5) buffer PressureBuffer { float pressure[]; };

// Large dispatches are a 2D grid of groups (maxComputeWorkGroupCount may be 65535): rows of
// gl_NumWorkGroups.x groups.
uint global_index() {
  return gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
}

// Squared distance in the scene's dimension (the z terms vanish in 2D).
float dist2(vec3 d) { return DIM == 2 ? dot(d.xy, d.xy) : dot(d, d); }
