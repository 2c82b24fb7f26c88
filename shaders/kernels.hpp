#pragma once
// The shared GPU program: embedded SPIR-V modules, the parameter block's C++ mirror, the
// specialization constants, the storage buffers and the passes of one step. Both backends execute
// exactly this description, so a new kernel or buffer is added here once, not per API.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "core/backend.hpp"
#include "core/particle_state.hpp"
#include "core/sim_config.hpp"

namespace sph::kernels {

enum class Kernel : std::uint32_t { density_pressure, force, integrate };
inline constexpr std::size_t kKernelCount = 3;
std::string_view name(Kernel);
// The module exactly as embedded (validated for vulkan1.0 and opengl4.5 at build time).
std::span<const std::uint32_t> spirv(Kernel);

// std140 mirror of `uniform Params` in common.glsl.
struct Params {
  float gravity[4];
  float box_min[4];
  float box_max[4];
  float cell_inv[4];
  std::uint32_t grid_dims[4];
  float h, h2, mass, rest_density;
  float stiffness, viscosity, dt, wall_damping;
  float poly6, spiky_grad, visc_lap, pad0;
  std::uint32_t n, pad1, pad2, pad3;
};
static_assert(offsetof(Params, gravity) == 0);
static_assert(offsetof(Params, box_min) == 16);
static_assert(offsetof(Params, box_max) == 32);
static_assert(offsetof(Params, cell_inv) == 48);
static_assert(offsetof(Params, grid_dims) == 64);
static_assert(offsetof(Params, h) == 80);
static_assert(offsetof(Params, h2) == 84);
static_assert(offsetof(Params, mass) == 88);
static_assert(offsetof(Params, rest_density) == 92);
static_assert(offsetof(Params, stiffness) == 96);
static_assert(offsetof(Params, viscosity) == 100);
static_assert(offsetof(Params, dt) == 104);
static_assert(offsetof(Params, wall_damping) == 108);
static_assert(offsetof(Params, poly6) == 112);
static_assert(offsetof(Params, spiky_grad) == 116);
static_assert(offsetof(Params, visc_lap) == 120);
static_assert(offsetof(Params, n) == 128);
static_assert(sizeof(Params) == 144);

inline constexpr std::uint32_t kParamsBinding = 0;

// Specialization constant ids (layout(constant_id = ...) in common.glsl).
enum SpecId : std::uint32_t {
  kSpecWorkgroupSize = 0,
  kSpecDimension = 1,
  kSpecHasGravity = 2,
  kSpecHasViscosity = 3,
  kSpecClampPressure = 4,
  kSpecWallModel = 5,
  kSpecNeighborMode = 6,
};
struct SpecConstant {
  std::uint32_t id;
  std::uint32_t value;  // booleans as 0/1 (VkBool32; GL takes the same 32-bit value)
};

// A storage buffer of the program. `state` buffers are uploaded from and read back into the
// ParticleState (see upload_contents / read_state); the others start zeroed.
struct StorageBuffer {
  std::uint32_t binding;
  std::string_view name;
  std::uint64_t bytes;
  bool state;
};

enum class PassKind { dispatch, fill_zero };

struct Pass {
  PassKind kind = PassKind::dispatch;
  Kernel kernel = Kernel::density_pressure;
  std::uint64_t invocations = 0;            // dispatch: threads needed (guarded in the kernel)
  std::uint32_t workgroup_size = 0;         // dispatch: the local size (spec constant 0)
  std::vector<SpecConstant> spec;           // dispatch: every constant, work-group size included
  std::vector<std::uint32_t> writes;        // bindings written: the barrier after the pass covers them
  std::uint32_t fill_binding = 0;           // fill_zero: which buffer
};

struct DispatchSize {
  std::uint32_t x = 1, y = 1;
};
// Groups for `invocations` threads: one row while it fits maxComputeWorkGroupCount[0], else a
// 2D grid of rows (the kernels compute their index from gl_NumWorkGroups). Throws Unsupported.
DispatchSize dispatch_size(std::uint64_t invocations, std::uint32_t workgroup_size, const DeviceLimits& limits);

class Program {
 public:
  // Checks the work-group size and the memory needed against the device (Unsupported).
  Program(const SimConfig& config, const DeviceInfo& device);

  const Params& params() const { return params_; }
  const std::vector<StorageBuffer>& buffers() const { return buffers_; }
  const std::vector<Pass>& step_passes() const { return passes_; }
  NeighborMode neighbor_mode() const { return neighbor_; }
  std::uint64_t device_bytes() const;  // every buffer the program needs, the UBO included

  // Contents for each buffer of buffers() in order: the packed state for state buffers, empty
  // (meaning zero-filled) otherwise.
  std::vector<std::vector<std::byte>> upload_contents(const ParticleState& state) const;
  // The state from the read-back contents of the state buffers (same order as buffers(), other
  // entries ignored).
  ParticleState read_state(const std::vector<std::vector<std::byte>>& contents) const;

 private:
  SimParams sim_;
  Params params_{};
  NeighborMode neighbor_;
  std::vector<StorageBuffer> buffers_;
  std::vector<Pass> passes_;
};

// The neighbour mode `automatic` resolves to on this device for this configuration.
NeighborMode resolve_neighbor_mode(const SimParams& p, const DeviceInfo& device);

}  // namespace sph::kernels
