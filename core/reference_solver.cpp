#include "core/reference_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "core/error.hpp"
#include "core/mirror_walls.hpp"
#include "core/parallel.hpp"

#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

namespace sph {

namespace {
// The CPU reference uses the grid above this many particles when the mode is automatic; its
// sums then run in cell order instead of index order (differences at double rounding only).
constexpr std::int64_t kCpuGridThreshold = 4096;

bool wants_grid(const SimParams& p) {
  return p.neighbor_mode == NeighborMode::grid ||
         (p.neighbor_mode == NeighborMode::automatic && p.particles > kCpuGridThreshold);
}
}  // namespace

ReferenceSolver::ReferenceSolver(const SimConfig& config, ParticleState initial, std::int64_t steps_taken)
    : config_(config), k_(kernel_constants(config.params())), state_(std::move(initial)), steps_(steps_taken) {
  if (steps_taken < 0) throw InvalidInput("a run's step count cannot be negative");
  if (static_cast<std::int64_t>(state_.size()) != config->particles)
    throw InvalidInput("initial state size differs from the configured particle count");
  state_.density.resize(state_.size(), 0.0);
  state_.pressure.resize(state_.size(), 0.0);
  force_.assign(state_.size(), glm::dvec3(0.0));
  force_pressure_.assign(state_.size(), glm::dvec3(0.0));
  force_viscous_.assign(state_.size(), glm::dvec3(0.0));
  if (wants_grid(config.params())) grid_.emplace(config->box, config->dimension, config->h, config->particles);
  if (is_boundary_particles(config->wall_model)) {
    boundary_.emplace(boundary_lattice(config.params()));
    const auto count = static_cast<std::int64_t>(boundary_->position.size());
    boundary_grid_.emplace(boundary_->box, config->dimension, config->h, count);
    boundary_grid_->build(boundary_->position);
    boundary_pressure_.assign(boundary_->position.size(), 0.0);
    boundary_density_.assign(boundary_->position.size(), config->rest_density);
    boundary_velocity_.assign(boundary_->position.size(), glm::dvec3(0.0));
  }
  if (config->continuity())
    for (const double rho : state_.density)
      if (!(rho > 0.0) || !std::isfinite(rho))
        throw InvalidInput("the continuity density needs every particle's initial density, finite and positive, in the state");
}

void ReferenceSolver::rebuild_grid() {
  if (grid_) grid_->build(state_.position);
}

template <class F>
void ReferenceSolver::for_each_candidate(std::size_t i, F&& f) const {
  if (grid_) {
    grid_->for_each_candidate(state_.position[i], f);
  } else {
    for (std::size_t j = 0; j < state_.size(); ++j) f(j);
  }
}

template <class F>
void ReferenceSolver::for_each_boundary_candidate(const glm::dvec3& x, F&& f) const {
  if (boundary_grid_) boundary_grid_->for_each_candidate(x, f);
}

void ReferenceSolver::update_boundary_particles() {
  if (!boundary_) return;
  const SimParams& p = config_.params();
  const double h2 = p.h * p.h;
  // The wall is at rest: its acceleration is 0, so the extrapolation's body force is gravity
  // (with the ramp's factor of this step).
  const glm::dvec3 gravity = gravity_ramp_factor(p, static_cast<double>(steps_) * p.dt) * p.gravity;
  const bool no_slip = p.wall_model == WallModel::boundary_no_slip;
  const auto n = static_cast<std::int64_t>(boundary_->position.size());
#pragma omp parallel for schedule(static) if (n >= kMinParallelParticles)
  for (std::int64_t ww = 0; ww < n; ++ww) {
    const auto w = static_cast<std::size_t>(ww);
    const glm::dvec3 xw = boundary_->position[w];
    double weight = 0.0, pressure = 0.0;
    glm::dvec3 rho_r(0.0), velocity(0.0);
    // Shepard weights of the poly6 kernel (any kernel of support h would do: it cancels).
    auto add = [&](std::size_t f) {
      const glm::dvec3 d = xw - state_.position[f];
      const double r2 = glm::dot(d, d);
      if (!(r2 < h2)) return;
      const double k = (h2 - r2) * (h2 - r2) * (h2 - r2);
      weight += k;
      pressure += k * state_.pressure[f];
      rho_r += (k * state_.density[f]) * d;
      velocity += k * state_.velocity[f];
    };
    if (grid_) {
      grid_->for_each_candidate(xw, add);  // outside the box: its border cells, which hold every fluid particle within h
    } else {
      for (std::size_t f = 0; f < state_.size(); ++f) add(f);
    }
    double pw = weight > 0.0 ? (pressure + glm::dot(gravity, rho_r)) / weight : 0.0;
    if (p.clamp_pressure) pw = std::max(pw, 0.0);
    boundary_pressure_[w] = pw;
    boundary_density_[w] = p.stiffness > 0.0 ? p.rest_density + pw / p.stiffness : p.rest_density;
    boundary_velocity_[w] = no_slip && weight > 0.0 ? -velocity / weight : glm::dvec3(0.0);
  }
}

namespace {

// The renormalisation matrix counts as invertible when det M > kRenormalizationDet (tr M / dim)^dim:
// the ratio of its eigenvalues' geometric to arithmetic mean, scale-free. A full neighbourhood
// gives about 1, a flat free surface (half a kernel) 1 as well; neighbours along a line give 0.
constexpr double kRenormalizationDet = 0.01;

}  // namespace

std::vector<glm::dvec3> ReferenceSolver::density_gradients() {
  rebuild_grid();
  return compute_density_gradients();
}

ReferenceSolver::DensityRates ReferenceSolver::density_rates() {
  rebuild_grid();
  return compute_density_rates();
}

std::vector<glm::dvec3> ReferenceSolver::compute_density_gradients() const {
  const SimParams& p = config_.params();
  const double h2 = p.h * p.h;
  const auto n = static_cast<std::int64_t>(state_.size());
  std::vector<glm::dvec3> grad(state_.size(), glm::dvec3(0.0));
#pragma omp parallel for schedule(static) if (n >= kMinParallelParticles)
  for (std::int64_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const glm::dvec3 xi = state_.position[i];
    const double rho_i = state_.density[i];
    const MirrorWalls walls = mirror_walls(p, xi);
    glm::dmat3 m(0.0);
    glm::dvec3 b(0.0);
    // grad_i W_ij = -G(r) d / r with d = x_i - x_j, so (x_j - x_i) (x) grad_i W_ij = (G / r) d d^T.
    auto add = [&](const glm::dvec3& xj, double rho_j) {
      const glm::dvec3 d = xi - xj;
      const double r2 = glm::dot(d, d);
      if (!(r2 < h2) || r2 == 0.0) return;
      const double r = std::sqrt(r2);
      const double gw = pressure_kernel_gradient(p, k_, r) / r * (p.mass / rho_j);
      m += gw * glm::outerProduct(d, d);
      b += (gw * (rho_i - rho_j)) * d;
    };
    for_each_candidate(i, [&](std::size_t j) {
      add(state_.position[j], state_.density[j]);
      if (walls.count > 0)
        for_each_mirror_image(walls, state_.position[j], [&](const glm::dvec3& x, const glm::dvec3&, const glm::dvec3&) {
          add(x, state_.density[j]);
        });
    });
    if (p.dimension == 2) m[2][2] = 1.0;  // the z row is empty in 2D; b.z = 0 keeps grad.z = 0
    const double trace = (m[0][0] + m[1][1] + (p.dimension == 3 ? m[2][2] : 0.0)) / p.dimension;
    const double det = glm::determinant(m);
    if (trace > 0.0 && det > kRenormalizationDet * std::pow(trace, p.dimension)) grad[i] = glm::inverse(m) * b;
  }
  return grad;
}

ReferenceSolver::DensityRates ReferenceSolver::compute_density_rates() const {
  const SimParams& p = config_.params();
  const double h2 = p.h * p.h;
  const auto n = static_cast<std::int64_t>(state_.size());
  DensityRates rates{std::vector<double>(state_.size(), 0.0), std::vector<double>(state_.size(), 0.0)};
  const std::vector<glm::dvec3> grad = p.has_delta() ? compute_density_gradients() : std::vector<glm::dvec3>();
#pragma omp parallel for schedule(static) if (n >= kMinParallelParticles)
  for (std::int64_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const glm::dvec3 xi = state_.position[i];
    const glm::dvec3 vi = state_.velocity[i];
    const double rho_i = state_.density[i];
    const glm::dvec3 gi = p.has_delta() ? grad[i] : glm::dvec3(0.0);
    const MirrorWalls walls = mirror_walls(p, xi);
    double continuity = 0.0, diffusion = 0.0;
    // One neighbour (or image) at xj; coincident ones have no direction and add nothing.
    auto add = [&](const glm::dvec3& xj, const glm::dvec3& vj, double rho_j, const glm::dvec3& gj) {
      const glm::dvec3 d = xi - xj;
      const double r2 = glm::dot(d, d);
      if (!(r2 < h2) || r2 == 0.0) return;
      const double r = std::sqrt(r2);
      const double gw = pressure_kernel_gradient(p, k_, r) / r;
      // m (v_i - v_j) . grad_i W_ij
      continuity -= p.mass * gw * glm::dot(vi - vj, d);
      // psi_ij . grad_i W_ij V_j = [2 (rho_j - rho_i) + (g_i + g_j) . d] G / r V_j
      if (p.has_delta()) diffusion += (p.mass / rho_j) * gw * (2.0 * (rho_j - rho_i) + glm::dot(gi + gj, d));
    };
    for_each_candidate(i, [&](std::size_t j) {
      const glm::dvec3 gj = p.has_delta() ? grad[j] : glm::dvec3(0.0);
      add(state_.position[j], state_.velocity[j], state_.density[j], gj);
      // An image moves as the reflection of its particle (free-slip sign under either mirror
      // model): the density rate is then the exact time derivative of the image's kernel term.
      if (walls.count > 0)
        for_each_mirror_image(walls, state_.position[j], [&](const glm::dvec3& x, const glm::dvec3& sign, const glm::dvec3&) {
          add(x, sign * state_.velocity[j], state_.density[j], sign * gj);
        });
    });
    // Boundary particles: at rest, continuity only (the diffusion is the fluid's own).
    for_each_boundary_candidate(xi, [&](std::size_t w) {
      const glm::dvec3 d = xi - boundary_->position[w];
      const double r2 = glm::dot(d, d);
      if (!(r2 < h2) || r2 == 0.0) return;
      continuity -= boundary_->mass * pressure_kernel_gradient(p, k_, std::sqrt(r2)) / std::sqrt(r2) * glm::dot(vi, d);
    });
    rates.continuity[i] = continuity;
    rates.diffusion[i] = p.has_delta() ? p.delta * 0.5 * p.h * std::sqrt(p.stiffness) * diffusion : 0.0;
  }
  return rates;
}

void ReferenceSolver::density_pressure() {
  const SimParams& p = config_.params();
  rebuild_grid();
  if (p.continuity()) {
    const DensityRates rates = compute_density_rates();
    for (std::size_t i = 0; i < state_.size(); ++i) {
      const double rho = state_.density[i] + p.dt * (rates.continuity[i] + rates.diffusion[i]);
      double pressure = p.stiffness * (rho - p.rest_density);
      if (p.clamp_pressure) pressure = std::max(pressure, 0.0);
      state_.density[i] = rho;
      state_.pressure[i] = pressure;
    }
    update_boundary_particles();
    return;
  }
  const double h2 = p.h * p.h;
  const auto n = static_cast<std::int64_t>(state_.size());
#pragma omp parallel for schedule(static) if (n >= kMinParallelParticles)
  for (std::int64_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const glm::dvec3 xi = state_.position[i];
    const MirrorWalls walls = mirror_walls(p, xi);
    double rho = 0.0;
    auto add = [&](const glm::dvec3& xj, double mass) {
      const glm::dvec3 d = xi - xj;
      const double r2 = glm::dot(d, d);
      if (r2 < h2) {
        const double w = h2 - r2;
        rho += mass * k_.poly6 * w * w * w;
      }
    };
    for_each_candidate(i, [&](std::size_t j) {
      add(state_.position[j], p.mass);
      if (walls.count > 0)
        for_each_mirror_image(walls, state_.position[j], [&](const glm::dvec3& x, const glm::dvec3&, const glm::dvec3&) { add(x, p.mass); });
    });
    for_each_boundary_candidate(xi, [&](std::size_t w) { add(boundary_->position[w], boundary_->mass); });
    double pressure = p.stiffness * (rho - p.rest_density);
    if (p.clamp_pressure) pressure = std::max(pressure, 0.0);
    state_.density[i] = rho;
    state_.pressure[i] = pressure;
  }
  update_boundary_particles();
}

const std::vector<glm::dvec3>& ReferenceSolver::forces() {
  const SimParams& p = config_.params();
  const double h2 = p.h * p.h;
  const auto n = static_cast<std::int64_t>(state_.size());
  // The gravity acting in this step: the ramp's factor at its start, t = steps dt.
  const glm::dvec3 gravity = gravity_ramp_factor(p, static_cast<double>(steps_) * p.dt) * p.gravity;
#pragma omp parallel for schedule(static) if (n >= kMinParallelParticles)
  for (std::int64_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const glm::dvec3 xi = state_.position[i];
    const glm::dvec3 vi = state_.velocity[i];
    const double pi = state_.pressure[i];
    const double rho_i = state_.density[i];
    // Without viscosity the neighbours' velocities are never read, as in the GPU kernels
    // (HAS_VISCOSITY): a non-finite velocity then moves only its own particle.
    const bool viscous = p.viscosity != 0.0;
    const MirrorWalls walls = mirror_walls(p, xi);
    glm::dvec3 f_pressure(0.0), f_viscosity(0.0);
    // One pair in range with d = x_i - x_j; `normal` is the direction to take when r = 0 (zero:
    // none, the pair's pressure force is then zero).
    // A neighbour of mass m_j (a fluid particle, an image or a boundary particle); `viscous_pair`:
    // whether it adds a viscous force.
    auto add_pair = [&](const glm::dvec3& d, double r2, double m_j, double rho_j, double pj, const glm::dvec3& vj,
                        const glm::dvec3& normal, bool viscous_pair) {
      const double r = std::sqrt(r2);
      const double coef = p.pressure_form == PressureForm::paper_mean
                              ? m_j * (pi + pj) / (2.0 * rho_j)
                              : rho_i * m_j * (pi / (rho_i * rho_i) + pj / (rho_j * rho_j));
      const double grad = p.pressure_kernel == PressureKernel::spiky
                              ? k_.spiky_grad * (p.h - r) * (p.h - r)
                              : k_.wendland_grad * (r / p.h) * std::pow(1.0 - r / p.h, 3);
      if (r > 0.0) {
        f_pressure += (coef * grad / r) * d;
      } else if (normal != glm::dvec3(0.0)) {
        f_pressure += (coef * grad) * glm::normalize(normal);
      }
      if (viscous && viscous_pair) f_viscosity += (m_j / rho_j * k_.visc_lap * (p.h - r)) * (vj - vi);
    };
    auto add = [&](const glm::dvec3& d, double r2, std::size_t j, const glm::dvec3& vj, const glm::dvec3& normal) {
      add_pair(d, r2, p.mass, state_.density[j], state_.pressure[j], vj, normal, true);
    };
    const bool no_slip = p.wall_model == WallModel::mirror_no_slip;
    for_each_candidate(i, [&](std::size_t j) {
      if (walls.count > 0)
        for_each_mirror_image(walls, state_.position[j], [&](const glm::dvec3& x, const glm::dvec3& sign, const glm::dvec3& normal) {
          const glm::dvec3 d = xi - x;
          const double r2 = glm::dot(d, d);
          if (r2 < h2) add(d, r2, j, no_slip ? -state_.velocity[j] : sign * state_.velocity[j], normal);
        });
      if (j == i) return;
      const glm::dvec3 d = xi - state_.position[j];
      const double r2 = glm::dot(d, d);
      // Coincident particles: the direction is undefined, the pair's pressure force is zero.
      if (r2 < h2) add(d, r2, j, state_.velocity[j], glm::dvec3(0.0));
    });
    const bool boundary_no_slip = p.wall_model == WallModel::boundary_no_slip;
    for_each_boundary_candidate(xi, [&](std::size_t w) {
      const glm::dvec3 d = xi - boundary_->position[w];
      const double r2 = glm::dot(d, d);
      if (r2 < h2 && r2 > 0.0)
        add_pair(d, r2, boundary_->mass, boundary_density_[w], boundary_pressure_[w], boundary_velocity_[w],
                 glm::dvec3(0.0), boundary_no_slip);
    });
    force_[i] = f_pressure + (viscous ? p.viscosity * f_viscosity : glm::dvec3(0.0)) + state_.density[i] * gravity;
    force_pressure_[i] = f_pressure;
    force_viscous_[i] = viscous ? p.viscosity * f_viscosity : glm::dvec3(0.0);
  }
  return force_;
}

std::vector<double> ReferenceSolver::summation_density_rates() const {
  const SimParams& p = config_.params();
  const double h2 = p.h * p.h;
  const auto n = static_cast<std::int64_t>(state_.size());
  std::vector<double> rate(state_.size(), 0.0);
#pragma omp parallel for schedule(static) if (n >= kMinParallelParticles)
  for (std::int64_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const glm::dvec3 xi = state_.position[i];
    const glm::dvec3 vi = state_.velocity[i];
    const MirrorWalls walls = mirror_walls(p, xi);
    double sum = 0.0;
    // d/dt m W(x_i - x_j) = m (v_i - v_j) . grad W; grad W_poly6 = -6 poly6 (h^2 - r^2)^2 d.
    auto add = [&](const glm::dvec3& xj, const glm::dvec3& vj) {
      const glm::dvec3 d = xi - xj;
      const double r2 = glm::dot(d, d);
      if (!(r2 < h2)) return;
      sum -= p.mass * 6.0 * k_.poly6 * (h2 - r2) * (h2 - r2) * glm::dot(vi - vj, d);
    };
    for_each_candidate(i, [&](std::size_t j) {
      add(state_.position[j], state_.velocity[j]);
      if (walls.count > 0)
        for_each_mirror_image(walls, state_.position[j], [&](const glm::dvec3& x, const glm::dvec3& sign, const glm::dvec3&) {
          add(x, sign * state_.velocity[j]);
        });
    });
    for_each_boundary_candidate(xi, [&](std::size_t w) {
      const glm::dvec3 d = xi - boundary_->position[w];
      const double r2 = glm::dot(d, d);
      if (r2 < h2) sum -= boundary_->mass * 6.0 * k_.poly6 * (h2 - r2) * (h2 - r2) * glm::dot(vi, d);
    });
    rate[i] = sum;
  }
  return rate;
}

ReferenceSolver::EnergyRates ReferenceSolver::energy_rates() {
  const SimParams& p = config_.params();
  EnergyRates e;
  std::vector<double> internal_rate, diffusion_rate;
  if (p.continuity()) {
    rebuild_grid();
    for (std::size_t i = 0; i < state_.size(); ++i) {
      double pressure = p.stiffness * (state_.density[i] - p.rest_density);
      if (p.clamp_pressure) pressure = std::max(pressure, 0.0);
      state_.pressure[i] = pressure;
    }
    update_boundary_particles();
    DensityRates rates = compute_density_rates();
    internal_rate = std::move(rates.continuity);
    diffusion_rate = std::move(rates.diffusion);
  } else {
    density_pressure();  // rebuilds the grid
    internal_rate = summation_density_rates();
    diffusion_rate.assign(state_.size(), 0.0);
  }
  forces();
  const double ramp = gravity_ramp_factor(p, static_cast<double>(steps_) * p.dt);
  for (std::size_t i = 0; i < state_.size(); ++i) {
    const double rho = state_.density[i];
    const glm::dvec3& v = state_.velocity[i];
    // F is a force density: the particle's force is (m / rho) F.
    e.pressure += p.mass / rho * glm::dot(v, force_pressure_[i]);
    e.viscous += p.mass / rho * glm::dot(v, force_viscous_[i]);
    e.gravity += ramp * p.mass * glm::dot(v, p.gravity);
    e.gravity_ramp += (ramp - 1.0) * p.mass * glm::dot(v, p.gravity);
    e.damping -= p.velocity_damping * p.mass * glm::dot(v, v);
    const double dedrho = state_.pressure[i] / (rho * rho);  // e'(rho) = p / rho^2 (clamped with p)
    e.internal += p.mass * dedrho * internal_rate[i];
    e.diffusion += p.mass * dedrho * diffusion_rate[i];
  }
  return e;
}

void ReferenceSolver::apply_walls(const SimParams& p, glm::dvec3& x, glm::dvec3& v) {
  const double damping = p.wall_damping;
  if (p.wall_model == WallModel::paper_one_wall) {
    for (int a = 0; a < p.dimension; ++a) {
      if (x[a] < p.box.min[a]) {
        x[a] = p.box.min[a];
        v[a] *= -damping;
        return;
      }
      if (x[a] > p.box.max[a]) {
        x[a] = p.box.max[a];
        v[a] *= -damping;
        return;
      }
    }
    return;
  }
  for (int a = 0; a < p.dimension; ++a) {
    if (x[a] < p.box.min[a]) {
      x[a] = p.box.min[a];
      v[a] *= -damping;
    } else if (x[a] > p.box.max[a]) {
      x[a] = p.box.max[a];
      v[a] *= -damping;
    }
  }
}

void ReferenceSolver::apply_gate(const SimParams& p, double t, const glm::dvec3& x_old, glm::dvec3& x, glm::dvec3& v) {
  if (!p.has_gate()) return;
  if (x_old.x <= p.gate_x && x.x > p.gate_x && x.y > p.box.min.y + p.gate_speed * t) {
    x.x = p.gate_x;
    v.x *= -p.wall_damping;
  }
}

void ReferenceSolver::integrate() {
  const SimParams& p = config_.params();
  const auto n = static_cast<std::int64_t>(state_.size());
  ++steps_;
  const double t = static_cast<double>(steps_) * p.dt;  // at the end of this step
#pragma omp parallel for schedule(static) if (n >= kMinParallelParticles)
  for (std::int64_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    glm::dvec3& x = state_.position[i];
    glm::dvec3& v = state_.velocity[i];
    const glm::dvec3 x_old = x;
    if (p.has_velocity_damping())
      v += p.dt * (force_[i] / state_.density[i] - p.velocity_damping * v);
    else
      v += p.dt * (force_[i] / state_.density[i]);
    x += p.dt * v;
    apply_gate(p, t, x_old, x, v);
    apply_walls(p, x, v);
  }
}

void ReferenceSolver::step() {
  density_pressure();
  forces();
  integrate();
}

// ---- the "cpu" backend ------------------------------------------------------------------

CpuBackend::CpuBackend() {
  info_.api = "cpu";
  info_.api_version = "reference (double precision)";
  info_.device = "host CPU, " + std::to_string(std::max(1u, std::thread::hardware_concurrency())) + " threads";
  info_.driver = "sph-bench reference solver";
  info_.software = true;
  info_.limits.max_workgroup_size_x = 1u << 20;
  info_.limits.max_workgroup_invocations = 1u << 20;
  for (auto& c : info_.limits.max_workgroup_count) c = 0xffffffffu;
}

void CpuBackend::load(const SimConfig& config, const ParticleState& initial, const Tuning& tuning) {
  check_tuning("cpu", {}, tuning);
  solver_.reset();
  solver_.emplace(config, initial);
}

BatchTiming CpuBackend::step(int k) {
  if (!solver_) throw Error("cpu backend: step before load");
  const auto t0 = std::chrono::steady_clock::now();
  for (int s = 0; s < k; ++s) solver_->step();
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return BatchTiming{k, t, t, t, TimingSource::cpu};
}

PassProfile CpuBackend::profile(int k) {
  if (!solver_) throw Error("cpu backend: profile before load");
  using Clock = std::chrono::steady_clock;
  auto seconds = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
  PassProfile p;
  p.steps = k;
  p.source = TimingSource::cpu;
  p.passes = {{"density_pressure", 0.0, k}, {"force", 0.0, k}, {"integrate", 0.0, k}};
  const auto start = Clock::now();
  for (int s = 0; s < k; ++s) {
    const auto t0 = Clock::now();
    solver_->density_pressure();
    const auto t1 = Clock::now();
    (void)solver_->forces();
    const auto t2 = Clock::now();
    solver_->integrate();
    const auto t3 = Clock::now();
    p.passes[0].device_seconds += seconds(t0, t1);
    p.passes[1].device_seconds += seconds(t1, t2);
    p.passes[2].device_seconds += seconds(t2, t3);
  }
  p.device_seconds = seconds(start, Clock::now());
  return p;
}

ParticleState CpuBackend::read_state() {
  if (!solver_) throw Error("cpu backend: read_state before load");
  return solver_->state();
}

NeighborMode CpuBackend::active_neighbor_mode() const {
  return solver_ && solver_->uses_grid() ? NeighborMode::grid : NeighborMode::brute;
}


}  // namespace sph
