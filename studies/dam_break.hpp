#pragma once
// Study 2: the dam break against Martin & Moyce (1952). A column a wide and 2a high collapses
// along the floor; its surge front Z (from the left wall) is recorded against time,
// non-dimensionally Z/a against T = t sqrt(2 g / a), and compared with the experiment's points
// up to T = 3.5.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "studies/experiment.hpp"
#include "studies/run.hpp"

namespace sph::studies {

struct ExperimentPoint {
  double T;  // t sqrt(2 g / a)
  double Z;  // front / a
};
// Martin & Moyce (1952), Fig. 3, the series for a = 2.25 in (n^2 = 2): 15 points, T = 0.832 ...
// 9.237, from the shipped file studies/data/martin_moyce_1952.csv (martin_moyce_series()).
const std::vector<ExperimentPoint>& martin_moyce_experiment();
// A surge-front series (quantity surge_front) as points.
std::vector<ExperimentPoint> front_points(const ExperimentSeries& series);
// The goal's error is taken over the points up to this T (the early collapse, before the built-in
// scene's 5a tank would stop the front; the study's own tank is longer, see tank_length).
inline constexpr double kMartinMoyceErrorTmax = 3.5;

// How the front is read from the particles (x measured from the left wall, in units of a).
enum class FrontDefinition {
  neighbors,   // the furthest particle with at least 2 neighbours within h (Metrics::surge_front)
  percentile,  // the 99.5th percentile of the particles' x
};
std::string_view to_string(FrontDefinition);
inline constexpr FrontDefinition kFrontDefinitions[] = {FrontDefinition::neighbors, FrontDefinition::percentile};

// The front of a state by one definition, in the scene's length units.
double front_position(const SimConfig& config, const ParticleState& state, FrontDefinition def);

struct FrontSample {
  double T = 0.0;
  double Z_neighbors = 0.0;   // front / a
  double Z_percentile = 0.0;
  double Z(FrontDefinition d) const { return d == FrontDefinition::neighbors ? Z_neighbors : Z_percentile; }
};

// The simulation interpolated linearly in T at each experimental point up to T_max; the error is
// the RMS of (Z_sim - Z_exp) / Z_exp over those points. Points beyond the simulated range are
// left out; `points` says how many were compared (none: rms and mean are NaN).
struct FrontError {
  std::vector<double> T, experiment, simulation, relative;
  double rms = 0.0;
  double mean = 0.0;  // mean relative error: its sign says ahead (+) or behind (-)
  int points = 0;
  // A diagnostic, not the error: the delay dT in [0, 1] that, applied to the simulation (its
  // front at T - dT compared with the experiment's at T), gives the smallest RMS, and that RMS.
  // A front that is only ahead because the experiment's gate took time to open fits well with
  // some dT > 0; one that is too fast throughout does not.
  double best_delay_T = 0.0;
  double rms_after_delay = 0.0;
};
// `delay` shifts the simulation later by that much T (the diagnostic above; 0 for the error).
FrontError front_error(const std::vector<FrontSample>& curve, FrontDefinition def,
                       double T_max = kMartinMoyceErrorTmax, double delay = 0.0);
FrontError front_error(const std::vector<FrontSample>& curve, FrontDefinition def,
                       const std::vector<ExperimentPoint>& experiment, double T_max, double delay = 0.0);

// Where the energy goes (ReferenceSolver::EnergyRates, integrated over the samples by the
// trapezoidal rule): at each sample the kinetic, potential (above the floor) and internal energy,
// and the work done since the start by the viscous forces, by the delta-SPH diffusion and by the
// discretisation's own imbalance (pressure power plus internal energy rate: what the model does
// not conserve), and with a gravity ramp (SimParams::gravity_ramp) what the ramp withholds while
// gravity is not yet full (EnergyRates::gravity_ramp: the potential is always full gravity's),
// and with a velocity damping (SimParams::velocity_damping) the work of its drag.
// total - initial - those works is what the walls' clamps, the time stepping and the sampling
// leave (the residual).
struct EnergySample {
  double T = 0.0;
  double kinetic = 0.0, potential = 0.0, internal = 0.0, total = 0.0;
  double viscous_power = 0.0, diffusion_power = 0.0, imbalance_power = 0.0, ramp_power = 0.0, damping_power = 0.0;
  double work_viscous = 0.0, work_diffusion = 0.0, work_imbalance = 0.0, work_gravity_ramp = 0.0, work_damping = 0.0;
};
struct EnergyBudget {
  std::vector<EnergySample> samples;
  double initial = 0.0;
  double max_rise = 0.0;  // max over samples of (total - initial) / initial
  double T_max_rise = 0.0;
  bool with_rates = false;  // the works were computed (DamBreakSettings::energy_budget)
};
nlohmann::json to_json(const EnergyBudget& budget);

struct DamBreakSettings {
  std::string backend = "cpu";
  std::string scene = "martin_moyce";  // any 2D scene whose first block is the column
  std::vector<std::int64_t> particles = {1250, 5000, 20000};
  std::vector<Variant> variants = {{"default", {}}};
  Overrides extra;            // applied to every run after the variant's
  double T_end = 3.5;         // last sample
  double T_sample = 0.05;     // sampling interval of the front
  ExperimentSeries experiment = martin_moyce_series();  // --experiment FILE (quantity surge_front)
  // The tank's length in column widths a (box.max.x = box.min.x + tank_length a); 0: long
  // enough for the experiment: 1.1 times its largest Z/a, rounded up (16 a for Martin & Moyce,
  // whose last point is at 13.97 a), never shorter than the scene's own. The front then never
  // meets the far wall before the last experimental point.
  double tank_length = 0.0;
  // The energy's rates (ReferenceSolver::energy_rates on every sampled state, a few steps' worth
  // of CPU work each): the works of the budget. Off: the energies alone.
  bool energy_budget = true;
  // Non-empty: each run's sampled states as a time series (CSV, .vtp, particles.pvd) in
  // series_dir/<variant>_n<N>/, one at least every series_every (in T; 0: every sample).
  std::string series_dir;
  double series_every = 0.0;
};

// The tank length a study uses (see DamBreakSettings::tank_length), in column widths.
double tank_length_for(const SceneSpec& spec, const DamBreakSettings& settings);
SceneSpec with_tank_length(SceneSpec spec, double length_in_a);

struct DamBreakRun {
  Variant variant;
  std::int64_t particles = 0;
  double spacing = 0.0, h = 0.0, dt = 0.0;
  double a = 0.0;  // column width
  nlohmann::json config;
  std::vector<FrontSample> curve;
  FrontError error_neighbors, error_percentile;
  const FrontError& error(FrontDefinition d) const {
    return d == FrontDefinition::neighbors ? error_neighbors : error_percentile;
  }
  FrontError error_all_neighbors, error_all_percentile;  // every experimental point within T_end
  EnergyBudget energy;
  StabilityVerdict verdict;
  nlohmann::json timing;
  double simulated_per_device_second = 0.0;
};

// What a run samples besides the front (the study's settings; the cost study takes the defaults).
struct DamBreakSampling {
  const ExperimentSeries* experiment = nullptr;  // nullptr: Martin & Moyce
  bool energy = false;                           // the energies at every sample
  bool energy_rates = false;                     // and the works (DamBreakSettings::energy_budget)
  std::string series_dir;                        // non-empty: the sampled states kept there (keep_series)
  double series_every = 0.0;                     // at least this many T between kept states
};

// The column width a of a dam-break scene: the x extent of its first block.
double column_width(const SceneSpec& spec);

// One dam break sampled every T_sample up to T_end (an unstable run stops where it failed).
// With `captured`, the state after `capture_step` steps is stored there too (the cost study's
// agreement error); it stays empty when the run failed before. `extra` (the user's --set keys)
// applies over the variant's keys; `choices` (a study's own neighbour mode) over both.
DamBreakRun run_dam_break(Backend& backend, const SceneSpec& spec, std::int64_t particles, const Variant& variant,
                          const Overrides& extra, const RunChoices& choices, double T_end, double T_sample, std::int64_t capture_step = -1,
                          ParticleState* captured = nullptr, const DamBreakSampling& sampling = {});

struct DamBreakStudy {
  DamBreakSettings settings;
  // Resolution-major (every configuration at the first count, then the next), so that a study
  // stopped at a time limit has every configuration at the resolutions it finished.
  std::vector<DamBreakRun> runs;
  bool complete = false;  // false while running (the partial files `keep` writes)
};
// `keep` (optional) is handed the study after every run, for a results file that survives a
// study stopped before its end.
DamBreakStudy run_dam_break_study(const DamBreakSettings& settings, BackendPool& pool, Progress& progress,
                                  const std::function<void(const DamBreakStudy&)>& keep = {});
// The study's results file (schema in studies/README.md).
nlohmann::json to_json(const DamBreakStudy& study);

}  // namespace sph::studies
