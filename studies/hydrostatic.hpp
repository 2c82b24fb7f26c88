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
};
inline constexpr double kRingingWindow = 0.1;  // s: the goal's window, [ringing_time - 0.1, ringing_time]
inline constexpr double kRingingGoal = 0.05;   // of the weight

struct RingingResult {
  bool run = false;
  std::vector<double> t, load;  // s, bottom-row pressure / (rho0 g H)
  double amplitude = 0.0;       // half peak-to-peak of load over the last window
  double mean = 0.0;            // its mean there (1 minus the bottom row's height, plus the model's bias)
  double first_amplitude = 0.0; // the same over the first period (how hard it rang at the start)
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
  RingingResult ringing;
  bool meets_goals() const { return verdict.stable && density_dev_mean_pct < 1.0 && layer_profile_error < 0.05; }
};

// The p = 0 start of a column (see HydrostaticSettings::ringing_time).
RingingResult run_ringing(Backend& backend, const SceneSpec& spec, std::int64_t particles, const HydrostaticSettings& settings);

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
