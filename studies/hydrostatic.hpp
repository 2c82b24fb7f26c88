#pragma once
// Study 3: a column at rest under gravity (scenes `hydrostatic`, `hydrostatic_3d`). After it has
// settled: mean and max density deviation over the interior, and the pressure profile against
// p = rho0 g (H - y) as RMS(p_sim - p_exact) / (rho0 g H).
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "studies/run.hpp"

namespace sph::studies {

inline constexpr double kRingingWindow = 0.1;  // s: the goal's window, [ringing_time - 0.1, ringing_time]
// The ringing run's gravity ramp, in periods 4H/c. A ramp of T = n periods excites the breathing
// mode (period tau) of an undamped linear column by |cos(pi n)| / (4 n^2 - 1) of what a sudden
// load does (the Fourier transform of the ramp's half-sine rate at 2 pi / tau; zero at n = 1.5,
// 2.5, ..., a cancellation that needs the SPH column's period exactly), 1/255 at n = 8. 8 periods
// is 0.72 s for the built-in columns (H = 1 m), two periods before the goal's window, the last
// 0.1 s of 1 s; fewer left the 3D lattice's sideways rearrangement under the load ringing near
// the goal. What each length gives, and the sizes where the lattice gives way whatever the ramp:
// results/validation/software/ringing_ramp/README.md, results/validation/h200/ringing_ramp/README.md.
inline constexpr double kDefaultRingingRampPeriods = 8.0;

struct HydrostaticSettings {
  std::string backend = "cpu";
  std::vector<std::string> scenes = {"hydrostatic", "hydrostatic_3d"};
  std::vector<std::int64_t> particles = {800};  // per scene, in order (the last repeats)
  Variant variant{"default", {}};
  Overrides extra;
  // Settling: the start-up sound waves are damped by a raised artificial viscosity for
  // settle_time, then the column runs on with the configuration's own viscosity for hold_time
  // and is measured at the end (viscosity does no work on a fluid at rest, so the state measured
  // is the configuration's own equilibrium). Times in seconds; 0 picks them from the column's
  // sound crossing time (see hydrostatic.cpp).
  double settle_alpha = 0.3;
  double settle_time = 0.0;
  double hold_time = 0.0;
  // The start from p = 0 (the lattice at rest density, the configuration's own viscosity and
  // density model, no settling): the floor carries nothing at first, the column falls and rings
  // at its breathing period 4H/c. Run for ringing_time (s; 0: not run), the load on the floor
  // (the bottom row's mean pressure over rho0 g H) sampled ringing_samples_per_period times a
  // period; the ringing is half its peak-to-peak over the last kRingingWindow seconds.
  double ringing_time = 1.0;
  int ringing_samples_per_period = 16;
  // The same start again under a gravity ramp (SimParams::gravity_ramp) of this many periods
  // 4H/c, so that it scales with the column's depth and sound speed (0: not run). The ramp avoids
  // exciting the breathing mode; it damps nothing (kDefaultRingingRampPeriods says why 4).
  double ringing_ramp_periods = kDefaultRingingRampPeriods;
  // The same ramped start a third time, damped while the load is applied: during the ramp a
  // velocity damping (SimParams::velocity_damping) and, if asked, a raised artificial viscosity;
  // from the ramp's end neither (the state carried over as the settled column's is, into the
  // configuration's own parameters). A start procedure (dynamic relaxation): the transient it
  // damps is the lattice's at rest density taking its load, an artefact of the initial condition.
  // The damping rate: ringing_damping_rate in 1/s (0: none), or (kRingingAuto) the rate under
  // which every mode decays kSlowestModeEfolds e-foldings over the ramp, 2 kSlowestModeEfolds / T
  // (a drag damps every mode's amplitude as exp(-rate t / 2)), as the settling's time gives the
  // settling. The viscosity: ringing_damping_alpha (0: the configuration's own), or (kRingingAuto)
  // the alpha under which the slowest mode decays kSlowestModeEfolds e-foldings over the ramp, at
  // most the time step's viscous bound (run_ringing). Not run without a ramp (ringing_ramp_periods 0).
  bool ringing_damped = true;
  double ringing_damping_rate = -1.0;
  double ringing_damping_alpha = 0.0;
};
// ringing_damping_rate, ringing_damping_alpha: chosen from the e-foldings (see ringing_damped).
inline constexpr double kRingingAuto = -1.0;
inline constexpr double kRingingGoal = 0.05;   // of the weight
// e-foldings of the column's slowest mode (wave number pi / 2H) that the settling's time and the
// damped ramp's viscosity give: e^-4, under 2 % of a mode's amplitude left.
inline constexpr double kSlowestModeEfolds = 4.0;

struct RingingResult {
  bool run = false;
  double ramp_time = 0.0;       // s: the gravity ramp's duration (0: none, gravity from the start)
  double ramp_periods = 0.0;    // the same in periods 4H/c
  std::vector<double> t, load;  // s, bottom-row pressure / (rho0 g H)
  double amplitude = 0.0;       // half peak-to-peak of load over the last window
  double mean = 0.0;            // its mean there (1 minus the bottom row's height, plus the model's bias)
  double first_amplitude = 0.0; // the same over the first period (how hard it rang at the start)
  bool damped = false;          // the ramp run damped, then the configuration's own parameters
  double damping_rate = 0.0;    // velocity_damping (1/s) during the ramp (damped runs only)
  double damping_alpha = 0.0;   // viscosity_alpha during the ramp (damped runs only)
  // The state at ringing_time measured as the settled column is (measure_hydrostatic), at that
  // one instant: the ringing's swing is in it.
  double end_layer_profile_error = 0.0, end_density_dev_mean_pct = 0.0, end_density_dev_max_pct = 0.0;
  StabilityVerdict verdict;
  bool meets_goal() const { return run && verdict.stable && amplitude < kRingingGoal; }
};

// The exact column: depth from the fluid's volume at rest density, H = N m / (rho0 footprint).
struct HydrostaticResult {
  std::string scene;
  int dimension = 2;
  std::int64_t particles = 0;
  double spacing = 0.0, h = 0.0, dt = 0.0;
  double depth = 0.0;  // H
  double settle_time = 0.0, hold_time = 0.0;
  nlohmann::json config;
  // Interior: particles more than 2 h below the surface (SPH under-counts density near a free
  // surface, where the kernel is truncated).
  std::int64_t interior = 0;
  double density_dev_mean_pct = 0.0, density_dev_max_pct = 0.0;
  // The pressure profile error RMS(p - rho0 g (H - y)) / (rho0 g H): over the means of
  // horizontal layers h thick (the profile p(y), the goal's measure), and over every particle.
  // Per particle, WCSPH pressure is noisy: p = c^2 (rho - rho0) with c^2 = 200 g H (c = 10 v_max)
  // turns a 0.1 % density ripple into 20 % of rho0 g H, so the per-particle figure measures that
  // noise more than the profile. Both are averaged over the hold window first.
  double layer_profile_error = 0.0;
  double profile_error = 0.0;
  // -dp/dy of a linear fit to the layer means, in rho0 g: 1 for an exact column.
  double pressure_slope = 0.0;
  std::vector<double> layer_y, layer_pressure, layer_exact;
  double max_speed = 0.0;       // at the end: what is left of the start-up motion
  double sound_speed = 0.0;
  StabilityVerdict verdict;
  nlohmann::json timing;
  RingingResult ringing;         // from p = 0, gravity from the start
  RingingResult ringing_ramped;  // from p = 0 under the gravity ramp (ringing_ramp_periods)
  RingingResult ringing_damped;  // the same, damped while the ramp lasts (ringing_damped)
  bool meets_goals() const { return verdict.stable && density_dev_mean_pct < 1.0 && layer_profile_error < 0.05; }
};

// The p = 0 start of a column (see HydrostaticSettings::ringing_time), with gravity from the start
// or, ramp_periods > 0, under a gravity ramp of that many periods 4H/c (a --set gravity_ramp in
// the settings' overrides is replaced by it). A ramp that does not end before the ringing's window
// (the last kRingingWindow seconds of ringing_time) is refused (InvalidInput). `damped`: while the
// ramp lasts the velocity is damped and the viscosity raised as the settings say (see
// HydrostaticSettings::ringing_damped), then the state at the ramp's end runs on in the
// configuration's own parameters under full gravity, sampled and measured as the undamped run
// is; it needs a ramp (InvalidInput without one).
RingingResult run_ringing(Backend& backend, const SceneSpec& spec, std::int64_t particles, const HydrostaticSettings& settings,
                          double ramp_periods = 0.0, bool damped = false);

HydrostaticResult run_hydrostatic(Backend& backend, const SceneSpec& spec, std::int64_t particles,
                                  const HydrostaticSettings& settings);
// Measures a settled state (public for tests): density by the configuration's own sum.
void measure_hydrostatic(const Scene& scene, const ParticleState& state, HydrostaticResult& out);

struct HydrostaticStudy {
  HydrostaticSettings settings;
  std::vector<HydrostaticResult> results;
};
HydrostaticStudy run_hydrostatic_study(const HydrostaticSettings& settings, BackendPool& pool, Progress& progress);
nlohmann::json to_json(const HydrostaticStudy& study);

}  // namespace sph::studies
