#pragma once
// Study 5: stability. A map over time step (0.25x to 16x the preset's dt) and stiffness (0.1x to
// 100x the preset's k) per preset, each run classified by the blow-up detector with its reason
// and step, the largest stable CFL number found by bisection; and stress cases (coincident
// particles, particles on walls and corners, an overlapping dense block, very high viscosity,
// zero gravity, a long run) run on every backend, each checked for non-finite values and judged.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "studies/run.hpp"

namespace sph::studies {

struct StabilityMapSettings {
  std::string backend = "cpu";
  Preset preset = Preset::physical;
  std::string scene;  // empty: dam_break for paper, martin_moyce for physical
  std::int64_t particles = 1000;
  std::vector<double> dt_factors = {0.25, 0.5, 1, 2, 4, 8, 16};
  std::vector<double> stiffness_factors = {0.1, 0.3, 1, 3, 10, 30, 100};
  // Simulated time of each run, in steps of the preset's own dt (a run at 0.25x dt takes 4x as
  // many steps); the detector checks `checks` times, evenly spaced (and at the end).
  std::int64_t base_steps = 1500;
  int checks = 100;
  int bisections = 4;  // refinements of the largest stable dt at stiffness 1x
  Overrides extra;
};

struct StabilityCell {
  double dt_factor = 1.0, stiffness_factor = 1.0;
  double dt = 0.0, stiffness = 0.0;
  // dt (c + v_max) / h with c = sqrt(k) of this run and v_max = sqrt(2 g H) (the preset's)
  double cfl_number = 0.0;
  std::int64_t steps = 0;
  StabilityVerdict verdict;
  double failure_time = kNaN;  // simulated seconds at the failing check
  double max_step_move_h = 0.0, max_speed = 0.0;  // largest seen at a check
};

struct StabilityMap {
  StabilityMapSettings settings;
  std::string scene;
  double base_dt = 0.0, base_stiffness = 0.0, v_max = 0.0, h = 0.0;
  std::vector<StabilityCell> cells;   // dt_factor-major
  std::vector<StabilityCell> refine;  // bisection runs at stiffness 1x
  double largest_stable_dt_factor = kNaN;
  double largest_stable_cfl = kNaN;    // CFL number of that dt at the preset's stiffness
  double smallest_unstable_dt_factor = kNaN;
};
StabilityMap run_stability_map(const StabilityMapSettings& settings, BackendPool& pool, Progress& progress);
nlohmann::json to_json(const StabilityMap& map);

// One run for the map (public for tests): preset scene with dt and stiffness scaled.
StabilityCell run_stability_cell(Backend& backend, const SceneSpec& spec, const StabilityMapSettings& settings,
                                 double dt_factor, double stiffness_factor);

// ---- stress cases -------------------------------------------------------------------------

struct StressCase {
  std::string name;
  std::string description;
  SceneSpec spec;
  Preset preset = Preset::physical;
  std::optional<std::int64_t> particles;  // none: the scene's explicit particles only
  Overrides overrides;
  RunChoices choices;  // the case's own neighbour mode (typed, not a --set key)
  std::int64_t steps = 500;
  std::int64_t check_every = 10;
  // What a correct solver does, for the report (not asserted by the study itself).
  std::string expectation;
};
// The cases of the issue, at sizes the CPU runs in seconds; `long_steps` and `long_particles`
// set the long paper run (the paper's own is N = 20000).
std::vector<StressCase> stress_cases(std::int64_t long_steps = 5000, std::int64_t long_particles = 2000);

struct StressResult {
  std::string name, backend, description, expectation;
  Preset preset = Preset::physical;
  std::int64_t particles = 0, steps = 0;
  bool finite = true;              // no non-finite position, velocity, density or pressure at any check
  std::int64_t first_non_finite = -1;
  StabilityVerdict verdict;        // the detector's first failure (the run goes on after it)
  double max_speed = 0.0, max_step_move_h = 0.0;
  double density_min = 0.0, density_max = 0.0;  // at the end, from the backend's own pass
};
// Runs every step of the case whatever the detector says, so that finiteness is known to the end.
StressResult run_stress_case(Backend& backend, const std::string& backend_name, const StressCase& c);

struct StressStudy {
  std::vector<std::string> backends;
  std::vector<StressResult> results;
  std::vector<std::string> skipped;
};
StressStudy run_stress_study(const std::vector<std::string>& backends, const std::vector<StressCase>& cases,
                             BackendPool& pool, Progress& progress);
nlohmann::json to_json(const StressStudy& study);

// Whether every attribute of every particle is finite (density and pressure included).
bool all_finite(const ParticleState& s);

}  // namespace sph::studies
