#pragma once
// Study 4: run time against error. The Martin & Moyce dam break is swept over the CFL number
// (0.05 upwards until the detector fires), resolution, neighbour mode and backend; each run
// records simulated seconds per second of device time (BatchTiming) against two errors:
//   - the front error against the experiment (study 2's RMS, neighbour front definition);
//   - the agreement error: RMS position deviation, in h, at T_agreement from the CPU double
//     reference at the same resolution and the smallest CFL number (reference_cfl), i.e. how far
//     the time step and the float arithmetic take a run from the converged trajectory.
// Points no other point beats on both speed and error form the Pareto front.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "studies/dam_break.hpp"
#include "studies/run.hpp"

namespace sph::studies {

struct CostSettings {
  std::vector<std::string> backends = {"cpu"};
  std::vector<std::string> neighbours = {"brute", "grid"};
  std::vector<std::int64_t> particles = {1250, 5000, 20000};
  // Swept in increasing order; a series (backend, neighbour, N) stops at its first unstable run.
  std::vector<double> cfls = {0.05, 0.1, 0.15, 0.25, 0.35, 0.5, 0.7, 1.0, 1.4, 2.0};
  std::string scene = "martin_moyce";
  Variant variant{"default", {}};
  Overrides extra;
  double T_end = 3.5, T_sample = 0.05;
  double T_agreement = 1.0;
  double reference_cfl = 0.05;
  // The configuration a user gets without options (marked on the plots): the preset's CFL
  // number and neighbour mode; 0 particles means the scene's default count.
  double default_cfl = 0.25;
  std::string default_neighbour = "brute";
  std::int64_t default_particles = 0;
};

struct CostPoint {
  std::string backend, neighbour, neighbour_active;
  std::int64_t particles = 0;
  double cfl = 0.0, dt = 0.0;
  std::int64_t steps = 0;
  double device_seconds = 0.0;
  double simulated_per_second = 0.0;  // simulated seconds per device second
  std::string timing_source;
  StabilityVerdict verdict;
  double front_error = kNaN;             // RMS, neighbour definition
  double front_error_percentile = kNaN;  // RMS, 99.5th percentile
  double agreement_rms_h = kNaN, agreement_max_h = kNaN;
  bool is_default = false;
  bool pareto_front = false, pareto_agreement = false;
  // The run's per-pass device time when its backend is a ProfiledBackend (null otherwise).
  nlohmann::json passes;
};

struct CostStudy {
  CostSettings settings;
  std::vector<CostPoint> points;
  std::vector<std::string> skipped;
  bool complete = false;  // false while the sweep runs (a partial study: its points so far)
};
// `after_point`, when given, sees the study (Pareto marks included) after every point, so that a
// caller can keep what is done if the run is stopped: the sweep takes minutes to hours.
CostStudy run_cost_study(const CostSettings& settings, BackendPool& pool, Progress& progress,
                         const std::function<void(const CostStudy&)>& after_point = {});
nlohmann::json to_json(const CostStudy& study);

// Marks the points no other stable point dominates (at least as fast and at most as wrong, better
// in one); `error` picks the objective. Unstable points and points without that error never are.
void mark_pareto(std::vector<CostPoint>& points, double CostPoint::*error, bool CostPoint::*flag);

}  // namespace sph::studies
