#pragma once
// Study 3: a column at rest under gravity (scenes `hydrostatic`, `hydrostatic_3d`). After it has
// settled: mean and max density deviation over the interior, and the pressure profile against
// p = rho0 g (H - y) as RMS(p_sim - p_exact) / (rho0 g H) (../shared/reference/validation.md).
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/studies/run.hpp"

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
  bool meets_goals() const { return verdict.stable && density_dev_mean_pct < 1.0 && layer_profile_error < 0.05; }
};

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
