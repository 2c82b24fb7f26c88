#include "shaders/kernels.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::kernels {

namespace embedded {
extern const std::uint32_t density_pressure[];
extern const std::size_t density_pressure_words;
extern const std::uint32_t force[];
extern const std::size_t force_words;
extern const std::uint32_t integrate[];
extern const std::size_t integrate_words;
}  // namespace embedded

std::string_view name(Kernel k) {
  switch (k) {
    case Kernel::density_pressure: return "density_pressure";
    case Kernel::force: return "force";
    case Kernel::integrate: return "integrate";
  }
  return "?";
}

std::span<const std::uint32_t> spirv(Kernel k) {
  switch (k) {
    case Kernel::density_pressure: return {embedded::density_pressure, embedded::density_pressure_words};
    case Kernel::force: return {embedded::force, embedded::force_words};
    case Kernel::integrate: return {embedded::integrate, embedded::integrate_words};
  }
  return {};
}

DispatchSize dispatch_size(std::uint64_t invocations, std::uint32_t wg, const DeviceLimits& limits) {
  const std::uint64_t groups = (invocations + wg - 1) / wg;
  const std::uint64_t max_x = std::max<std::uint32_t>(1, limits.max_workgroup_count[0]);
  const std::uint64_t max_y = std::max<std::uint32_t>(1, limits.max_workgroup_count[1]);
  if (groups <= max_x) return {static_cast<std::uint32_t>(std::max<std::uint64_t>(groups, 1)), 1};
  const std::uint64_t y = (groups + max_x - 1) / max_x;
  if (y > max_y)
    throw Unsupported(cat(invocations, " invocations need ", groups, " work groups of ", wg,
                          ", more than this device's ", max_x, " x ", max_y));
  // Balance the rows so that as few trailing groups as possible are idle.
  const std::uint64_t x = (groups + y - 1) / y;
  return {static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y)};
}

NeighborMode resolve_neighbor_mode(const SimParams& p, const DeviceInfo&) {
  if (p.neighbor_mode != NeighborMode::automatic) return p.neighbor_mode;
  return NeighborMode::brute_tiled;  // the fastest mode implemented so far
}

namespace {

constexpr std::uint32_t kPosition = 1, kVelocity = 2, kForce = 3, kDensity = 4, kPressure = 5;

void copy3(float (&dst)[4], const glm::dvec3& v) {
  for (int a = 0; a < 3; ++a) dst[a] = static_cast<float>(v[a]);
  dst[3] = 0.0f;
}

template <class T>
std::vector<std::byte> bytes_of(const std::vector<T>& v) {
  std::vector<std::byte> out(v.size() * sizeof(T));
  std::memcpy(out.data(), v.data(), out.size());
  return out;
}

template <class T>
std::vector<T> values_of(const std::vector<std::byte>& b) {
  std::vector<T> out(b.size() / sizeof(T));
  std::memcpy(out.data(), b.data(), out.size() * sizeof(T));
  return out;
}

}  // namespace

Program::Program(const SimConfig& config, const DeviceInfo& device) : sim_(config.params()) {
  const SimParams& p = sim_;
  const DeviceLimits& lim = device.limits;
  neighbor_ = resolve_neighbor_mode(p, device);
  if (neighbor_ == NeighborMode::grid)
    throw Unsupported("the grid neighbour search is not implemented on the GPU backends yet");

  const std::uint32_t wg = p.workgroup_size;
  if (lim.max_workgroup_size_x && wg > lim.max_workgroup_size_x)
    throw Unsupported(cat("work-group size ", wg, " exceeds this device's limit of ", lim.max_workgroup_size_x,
                          " (maxComputeWorkGroupSize[0])"));
  if (lim.max_workgroup_invocations && wg > lim.max_workgroup_invocations)
    throw Unsupported(cat("work-group size ", wg, " exceeds this device's limit of ", lim.max_workgroup_invocations,
                          " invocations (maxComputeWorkGroupInvocations)"));
  // brute_tiled: two vec4 tiles of wg entries in shared memory (force pass).
  if (neighbor_ == NeighborMode::brute_tiled && lim.max_shared_memory_bytes &&
      2ull * 16ull * wg > lim.max_shared_memory_bytes)
    throw Unsupported(cat("work-group size ", wg, " needs ", 32 * wg, " bytes of shared memory; this device has ",
                          lim.max_shared_memory_bytes));

  const KernelConstants k = kernel_constants(p);
  copy3(params_.gravity, p.gravity);
  copy3(params_.box_min, p.box.min);
  copy3(params_.box_max, p.box.max);
  params_.h = static_cast<float>(p.h);
  params_.h2 = static_cast<float>(p.h * p.h);
  params_.mass = static_cast<float>(p.mass);
  params_.rest_density = static_cast<float>(p.rest_density);
  params_.stiffness = static_cast<float>(p.stiffness);
  params_.viscosity = static_cast<float>(p.viscosity);
  params_.dt = static_cast<float>(p.dt);
  params_.wall_damping = static_cast<float>(p.wall_damping);
  params_.poly6 = static_cast<float>(k.poly6);
  params_.spiky_grad = static_cast<float>(k.spiky_grad);
  params_.visc_lap = static_cast<float>(k.visc_lap);
  params_.n = static_cast<std::uint32_t>(p.particles);

  const auto n = static_cast<std::uint64_t>(p.particles);
  buffers_ = {{kPosition, "position", 16 * n, true},
              {kVelocity, "velocity", 16 * n, true},
              {kForce, "force", 16 * n, false},
              {kDensity, "density", 4 * n, true},
              {kPressure, "pressure", 4 * n, true}};
  for (const auto& b : buffers_)
    if (lim.max_storage_buffer_bytes && b.bytes > lim.max_storage_buffer_bytes)
      throw Unsupported(cat("N = ", n, " needs a ", b.name, " buffer of ", b.bytes >> 20,
                            " MiB; this device binds at most ", lim.max_storage_buffer_bytes >> 20,
                            " MiB per storage buffer"));
  if (lim.device_memory_bytes && device_bytes() > lim.device_memory_bytes / 10 * 9)
    throw Unsupported(cat("N = ", n, " needs ", device_bytes() >> 20, " MiB of device memory; this device has ",
                          lim.device_memory_bytes >> 20, " MiB"));

  const std::vector<SpecConstant> spec = {
      {kSpecWorkgroupSize, wg},
      {kSpecDimension, static_cast<std::uint32_t>(p.dimension)},
      {kSpecHasGravity, glm::length(p.gravity) > 0.0 ? 1u : 0u},
      {kSpecHasViscosity, p.viscosity > 0.0 ? 1u : 0u},
      {kSpecClampPressure, p.clamp_pressure ? 1u : 0u},
      {kSpecWallModel, static_cast<std::uint32_t>(p.wall_model)},
      {kSpecNeighborMode, static_cast<std::uint32_t>(neighbor_)},
  };
  auto dispatch = [&](Kernel kernel, std::vector<std::uint32_t> writes) {
    Pass pass;
    pass.kind = PassKind::dispatch;
    pass.kernel = kernel;
    pass.invocations = n;
    pass.workgroup_size = wg;
    pass.spec = spec;
    pass.writes = std::move(writes);
    return pass;
  };
  passes_ = {dispatch(Kernel::density_pressure, {kDensity, kPressure}),
             dispatch(Kernel::force, {kForce}),
             dispatch(Kernel::integrate, {kPosition, kVelocity})};
}

std::uint64_t Program::device_bytes() const {
  std::uint64_t total = sizeof(Params);
  for (const auto& b : buffers_) total += b.bytes;
  return total;
}

std::vector<std::vector<std::byte>> Program::upload_contents(const ParticleState& s) const {
  const std::size_t n = s.size();
  std::vector<float> pos(4 * n), vel(4 * n), rho(n), pr(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      pos[4 * i + static_cast<std::size_t>(a)] = static_cast<float>(s.position[i][a]);
      vel[4 * i + static_cast<std::size_t>(a)] = static_cast<float>(s.velocity[i][a]);
    }
    rho[i] = i < s.density.size() ? static_cast<float>(s.density[i]) : 0.0f;
    pr[i] = i < s.pressure.size() ? static_cast<float>(s.pressure[i]) : 0.0f;
  }
  std::vector<std::vector<std::byte>> out;
  for (const auto& b : buffers_) {
    switch (b.binding) {
      case kPosition: out.push_back(bytes_of(pos)); break;
      case kVelocity: out.push_back(bytes_of(vel)); break;
      case kDensity: out.push_back(bytes_of(rho)); break;
      case kPressure: out.push_back(bytes_of(pr)); break;
      default: out.emplace_back(); break;
    }
  }
  return out;
}

ParticleState Program::read_state(const std::vector<std::vector<std::byte>>& contents) const {
  ParticleState s;
  s.dimension = sim_.dimension;
  const auto n = static_cast<std::size_t>(sim_.particles);
  s.resize(n);
  for (std::size_t b = 0; b < buffers_.size() && b < contents.size(); ++b) {
    if (!buffers_[b].state) continue;
    const auto f = values_of<float>(contents[b]);
    switch (buffers_[b].binding) {
      case kPosition:
      case kVelocity: {
        auto& dst = buffers_[b].binding == kPosition ? s.position : s.velocity;
        for (std::size_t i = 0; i < n && 4 * i + 2 < f.size(); ++i)
          dst[i] = glm::dvec3(f[4 * i], f[4 * i + 1], sim_.dimension == 3 ? f[4 * i + 2] : 0.0f);
        break;
      }
      case kDensity:
        for (std::size_t i = 0; i < n && i < f.size(); ++i) s.density[i] = f[i];
        break;
      case kPressure:
        for (std::size_t i = 0; i < n && i < f.size(); ++i) s.pressure[i] = f[i];
        break;
      default: break;
    }
  }
  return s;
}

}  // namespace sph::kernels
