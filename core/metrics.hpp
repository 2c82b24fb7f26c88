#pragma once
// Backend-neutral measurements of a particle state, and the blow-up detector built on them.
#include <cstdint>
#include <string>
#include <vector>

#include "core/particle_state.hpp"
#include "core/sim_config.hpp"

namespace sph {

struct Metrics {
  double density_dev_mean_pct = 0.0;  // mean |rho/rho0 - 1| in %, the model's density (model_density)
  double density_dev_max_pct = 0.0;
  double density_min = 0.0, density_max = 0.0;
  double kinetic_energy = 0.0;
  // m |g| height above the box's low corner along gravity. With a gravity ramp
  // (SimParams::gravity_ramp) g is the full gravity's, during the ramp too: the energy the fluid
  // will have in the field it settles in. K + U + E then falls while the ramp lasts, by the work
  // that the part of gravity not yet acting does not do as the fluid sinks under the growing load
  // (ReferenceSolver::EnergyRates::gravity_ramp), so the blow-up detector's energy-growth check
  // (DetectorLimits::energy_growth) holds as it stands. With the potential of the gravity acting
  // at the time it would instead grow from K + E to the full column's potential during the ramp.
  double potential_energy = 0.0;
  double internal_energy = 0.0;   // sum m e(rho), e = k (ln(rho/rho0) + rho0/rho - 1) (EOS energy)
  double total_energy = 0.0;
  glm::dvec3 momentum{0.0};
  double surge_front = 0.0;       // largest x - box.min.x of a particle with >= 2 neighbours
  std::int64_t non_finite = 0;    // particles with a non-finite position or velocity
  std::int64_t outside_box = 0;   // particles more than 1 h outside the box
  double max_speed = 0.0;
  double max_step_move_h = 0.0;   // |v| dt / h: the largest displacement of the last step, in h
  std::int64_t particles = 0;
};

// Densities by the configuration's own density sum at the state's positions (CPU, grid).
std::vector<double> density_at_positions(const SimConfig& config, const ParticleState& state);
// The configuration's density of each particle: the sum above for the summation model, the
// density the state carries for the continuity model (it is state there, not a function of the
// positions). What the metrics, the energy and the detector use.
std::vector<double> model_density(const SimConfig& config, const ParticleState& state);
// Neighbour counts within h (self excluded).
std::vector<int> neighbor_counts(const SimConfig& config, const ParticleState& state);

// `skip` (one flag per particle, non-zero: skipped) leaves particles out of every figure except
// the densities of the others, which still include them; the blow-up detector judges the
// particles that started outside the box apart this way.
Metrics compute_metrics(const SimConfig& config, const ParticleState& state,
                        const std::vector<std::uint8_t>* skip = nullptr);

// The surge front: the largest x (from the left wall) of a particle that has at least
// `min_neighbors` neighbours within h, so that isolated splashes do not count.
double surge_front(const SimConfig& config, const ParticleState& state, int min_neighbors = 2,
                   const std::vector<std::uint8_t>* skip = nullptr);

// Deviation between two states of the same particles, in units of h.
struct StateDeviation {
  double max_position_h = 0.0;
  double rms_position_h = 0.0;
  double max_density_rel = 0.0;  // max |rho_a - rho_b| / rho0
};
StateDeviation compare_states(const SimConfig& config, const ParticleState& a, const ParticleState& b);

enum class BlowUp { none, non_finite, escaped, density, fast_move, energy_growth };
std::string_view to_string(BlowUp);

struct DetectorLimits {
  // |rho/rho0 - 1|: above rest for every particle; below rest only where the pressure is not
  // clamped at zero and the particle has a full neighbourhood (free-surface and splash particles
  // are legitimately light, and a clamped pressure offers no tension against rarefaction).
  double density_band = 0.30;
  // The density band applies to configurations whose kernels are normalised (physical); the
  // paper preset's 3D kernels in 2D put every density far above rho0 by construction.
  bool check_density = true;
  // A move of more than max_move_h in one step says the time step no longer resolves the
  // particle's interactions. It is a blow-up only when the particle is also faster than
  // fast_speed_factor times the fastest speed the scene's energy allows (speed_bound() below):
  // the paper's own dt moves free-falling particles 0.86-0.99 h per step at N = 20000 (at most
  // the free-fall speed, and the energy keeps falling), which is under-resolved but bounded, and
  // is reported as the verdict's warning instead. The factor 2 leaves room for the surge of a
  // dam break, whose front runs at up to 2 sqrt(g H), sqrt(2) times the free-fall speed from H.
  // 0 makes every move over max_move_h a blow-up.
  double max_move_h = 0.9;
  double fast_speed_factor = 2.0;
  // Total energy may not grow by more than this fraction of max(|E0|, 0.01 M g L): the initial
  // energy or, when that is near zero (no gravity, a fluid at rest: any rounding would count as
  // growth), the energy of the whole mass M falling 1 % of the box height L (standard gravity
  // when the scene has none).
  double energy_growth = 0.10;
  double escape_h = 1.0;        // how far outside the box counts as escaped, in h
  // The same under the paper's one-wall-per-step rule. A particle pinned in a corner has its
  // first wall (x) violated step after step, so its second (y) waits and it drifts outside along
  // y for a few steps before coming back: at every count of Table I, within 300 steps, such
  // particles reach 1.23 h outside (tests/core_scenes_test.cpp). That is the paper's behaviour,
  // not an escape; a particle that really leaves keeps going and is caught at 2 h.
  double escape_h_one_wall = 2.0;
};

struct StabilityVerdict {
  bool stable = true;
  BlowUp reason = BlowUp::none;
  std::int64_t step = -1;  // the sample step at which it was first detected
  std::string message;
  // Not a blow-up: the first sample at which a particle moved more than max_move_h in a step at
  // a speed within the energy bound (an under-resolved time step, such as the paper's own).
  std::string warning;
  double max_step_move_h = 0.0;  // the largest seen at any sample
  // Particles that the layout placed outside the box (Scene::started_outside: only the paper
  // programs' own lattice beyond their N does that), judged apart: no check looks at them, but
  // they still push the others. How many there are, and how many of them had a non-finite
  // position or velocity at the latest sample (the paper's programs turn them into NaN).
  std::int64_t started_outside = 0;
  std::int64_t started_outside_non_finite = 0;
};

// The fastest speed a scene's energy allows a particle: sqrt(v0^2 + 2 |g| L + 2 e0), with v0
// the largest initial speed, L the box's extent along gravity and e0 the largest initial
// equation-of-state energy per unit mass (pressure turning into motion).
double speed_bound(const SimConfig& config, const ParticleState& initial);

// Checks successive states (at sample points); keeps the first failure.
class BlowUpDetector {
 public:
  explicit BlowUpDetector(const SimConfig& config, DetectorLimits limits = {});
  // `started_outside`: the indices of Scene::started_outside, judged apart. Non-finite values,
  // escapes and densities are then checked for the other particles only, and their non-finite
  // values counted (StabilityVerdict). The particles judged apart still push the others, with a
  // force the scene's energy does not bound: in the first step the paper's wall clamp puts the
  // lattice rows beyond the box onto the wall, each column into a few points of up to 399
  // coincident particles (dam_break, N = 60000: 39900 particles at 979 points), whose pressure
  // then drives the rest at up to 530 m/s (2.7 h a step; cube_drop, N = 40000) and
  // raises their energy by up to 28 % within 130 steps (dam_break, N = 60000; CPU reference).
  // So a fast move is a warning here, and the energy check is off.
  BlowUpDetector(const SimConfig& config, const std::vector<std::size_t>& started_outside, DetectorLimits limits = {});
  // Returns false once the run is judged unstable. `metrics` may be passed when already computed.
  bool check(std::int64_t step, const ParticleState& state, const Metrics* metrics = nullptr);
  const StabilityVerdict& verdict() const { return verdict_; }

 private:
  bool fail(BlowUp reason, std::int64_t step, std::string message);
  SimConfig config_;
  DetectorLimits limits_;
  bool have_initial_ = false;
  double initial_energy_ = 0.0;
  double energy_scale_ = 0.0;
  double speed_limit_ = 0.0;  // fast_speed_factor * speed_bound of the first state
  int interior_neighbors_ = 0;
  std::vector<std::uint8_t> skip_;  // per particle: started outside the box (empty: none did)
  StabilityVerdict verdict_;
};

}  // namespace sph
