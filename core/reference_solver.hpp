#pragma once
// The CPU reference: Algorithm 1 of the paper in double precision with the configuration's
// semantics, the expectation every GPU kernel is checked against. Also a Backend ("cpu").
#include <optional>
#include <vector>

#include "core/backend.hpp"
#include "core/boundary_particles.hpp"
#include "core/cell_list.hpp"

namespace sph {

class ReferenceSolver {
 public:
  // `steps_taken`: the steps a run has taken to reach `initial` (its clock: the gate's and the
  // gravity ramp's time is steps dt), 0 for a run's start; a solver made from a sampled state
  // (the energy budget's) gives the run's count so that its forces are the run's at that time.
  ReferenceSolver(const SimConfig& config, ParticleState initial, std::int64_t steps_taken = 0);

  // The three passes of one step, exposed for tests.
  // Summation: density from the positions. Continuity: the density advanced by one step of its
  // rate at the current positions and velocities (then the pressure), before the forces use it:
  // with the velocity updated from those forces this is symplectic Euler for (rho, v), so that
  // a sound wave neither grows nor decays by the time stepping alone.
  void density_pressure();                    // writes state().density, state().pressure
  // Continuity: d rho_i / dt at the current state, the continuity part and the delta-SPH
  // diffusion separately (public for tests and the energy budget). Needs the renormalised
  // density gradients first when delta > 0.
  struct DensityRates {
    std::vector<double> continuity, diffusion;
  };
  DensityRates density_rates();
  // <grad rho>_i = L_i sum_j (rho_j - rho_i) grad_i W_ij V_j with the renormalisation matrix
  // L_i = [sum_j (x_j - x_i) (x) grad_i W_ij V_j]^-1 (exact for a linear density field), or 0
  // where that matrix is near singular (a particle with neighbours on a line or fewer).
  std::vector<glm::dvec3> density_gradients();

  // Where the energy goes at the current state (W, the rates of the terms of d(K + U + E)/dt with
  // K kinetic, U potential, E the equation of state's internal energy sum m e(rho)): the power of
  // the pressure, viscous and gravity forces on the particles and the internal energy's rate
  // through the density (sum m p / rho^2 d rho / dt; summation: the rate of the poly6 sum at the
  // current velocities, continuity: the continuity part) and through the delta-SPH diffusion.
  // gravity cancels U's rate; pressure + internal is what the discretisation itself does not
  // conserve (0 for the continuity density with the symmetric force); viscous and diffusion are
  // the dissipation. Walls' clamps and the time stepping are not in it. The density and pressure
  // are those of the state (summation: summed again at the current positions).
  // With a gravity ramp (SimParams::gravity_ramp) `gravity` is the power of the gravity acting
  // now (the ramp's factor s times full gravity's), while U (Metrics::potential_energy) is always
  // the full gravity's potential: then gravity + U's rate = gravity_ramp = (s - 1) sum m g . v,
  // the rate at which K + U + E changes because gravity is not yet full (negative while the fluid
  // sinks under the growing load; 0 without a ramp and after it).
  // damping: the velocity damping's power, -velocity_damping sum m |v|^2 (0 without it).
  struct EnergyRates {
    double pressure = 0.0, viscous = 0.0, gravity = 0.0, internal = 0.0, diffusion = 0.0, gravity_ramp = 0.0,
           damping = 0.0;
  };
  EnergyRates energy_rates();
  // Force density F_i from the current density/pressure, gravity times the ramp's factor at
  // t = steps() dt (the step's start).
  const std::vector<glm::dvec3>& forces();
  void integrate();                           // uses the last forces(); applies the walls
  void step();                                // all three

  const ParticleState& state() const { return state_; }
  ParticleState& mutable_state() { return state_; }
  const SimConfig& config() const { return config_; }
  bool uses_grid() const { return grid_.has_value(); }
  // The boundary wall models' fixed particles (null under the other models) and, after
  // density_pressure(), their pressure, density and velocity (public for tests and the studies).
  const BoundaryLattice* boundary() const { return boundary_ ? &*boundary_ : nullptr; }
  const std::vector<double>& boundary_pressure() const { return boundary_pressure_; }
  const std::vector<double>& boundary_density() const { return boundary_density_; }
  const std::vector<glm::dvec3>& boundary_velocity() const { return boundary_velocity_; }
  std::int64_t steps() const { return steps_; }  // taken so far (the constructor's steps_taken included)

  // The paper's wall rule or every wall, per the configuration (public for tests).
  static void apply_walls(const SimParams& p, glm::dvec3& x, glm::dvec3& v);
  // The gate (SimParams::gate_x): x_old is the position before this step's move, t the time at
  // its end (public for tests).
  static void apply_gate(const SimParams& p, double t, const glm::dvec3& x_old, glm::dvec3& x, glm::dvec3& v);

 private:
  template <class F>
  void for_each_candidate(std::size_t i, F&& f) const;
  void rebuild_grid();
  // The boundary particles within the candidate cells of x (none without them).
  template <class F>
  void for_each_boundary_candidate(const glm::dvec3& x, F&& f) const;
  // Their pressure, density and velocity from the fluid's current state (the grid built).
  void update_boundary_particles();
  std::vector<glm::dvec3> compute_density_gradients() const;  // the grid built
  DensityRates compute_density_rates() const;
  std::vector<double> summation_density_rates() const;        // d/dt of the poly6 sum

  SimConfig config_;
  KernelConstants k_;
  ParticleState state_;
  std::vector<glm::dvec3> force_;
  std::vector<glm::dvec3> force_pressure_, force_viscous_;  // the last forces()' parts (energy_rates)
  std::optional<CellList> grid_;
  std::optional<BoundaryLattice> boundary_;
  std::optional<CellList> boundary_grid_;  // over boundary_->box, built once (the particles never move)
  std::vector<double> boundary_pressure_, boundary_density_;
  std::vector<glm::dvec3> boundary_velocity_;
  std::int64_t steps_ = 0;
};

class CpuBackend : public Backend {
 public:
  CpuBackend();
  const DeviceInfo& device() const override { return info_; }
  using Backend::load;
  void load(const SimConfig& config, const ParticleState& initial, const Tuning& tuning) override;
  BatchTiming step(int k) override;
  // The three phases timed by the host clock (the grid's rebuild is part of density_pressure).
  PassProfile profile(int k) override;
  ParticleState read_state() override;
  NeighborMode active_neighbor_mode() const override;

 private:
  DeviceInfo info_;
  std::optional<ReferenceSolver> solver_;
};

}  // namespace sph
