#pragma once
// What every validation study (and `sph run`) is built from: backends made once per study and
// reused, and one simulation on one backend advanced to sample points, its device time summed
// and every sample judged by the blow-up detector.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/backend.hpp"
#include "core/io.hpp"
#include "core/metrics.hpp"
#include "core/run_support.hpp"
#include "core/scene.hpp"
#include "core/stepping.hpp"

namespace sph::studies {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One backend per name for the life of a study: creating a Vulkan instance or an EGL display
// costs more than many of the runs, and load() may be called again with another configuration.
class BackendPool {
 public:
  explicit BackendPool(BackendMaker make) : make_(std::move(make)) {}
  Backend& get(const std::string& name);
  // Every backend made so far, by name (for the results' provenance).
  nlohmann::json devices() const;

 private:
  BackendMaker make_;
  std::map<std::string, std::unique_ptr<Backend>> backends_;
};

// A labelled set of parameter overrides: one configuration a study compares with others
// (a wall model, a viscosity, a resolution rule).
struct Variant {
  std::string label;
  Overrides overrides;
};
// "label:key=value;key=value" (the label alone means no overrides). Throws InvalidInput.
Variant parse_variant(const std::string& text);
nlohmann::json to_json(const Variant& v);

// One simulation on one backend: every study's runs and `sph run`. Loading is untimed; steps
// run in batches between samples (run_steps, core/stepping.hpp) and only their device time
// counts (BatchTiming::device_seconds), so the rate below is the simulation's own, without the
// read-backs and metrics of the samples.
class SimulationRun {
 public:
  // Loads `scene` with `tuning` into `backend` and checks the initial state (step 0).
  SimulationRun(Backend& backend, Scene scene, DetectorLimits limits = {}, const Tuning& tuning = {});

  // How later steps are batched: at most `max_batch` steps a batch (default kMaxBatch) and at
  // most what `observer` allows, which sees every batch (StepObserver: progress output; its
  // `done` counts the steps of the current advance_to or run_to call). The observer must
  // outlive the calls.
  void set_batching(int max_batch, const StepObserver* observer = nullptr);

  // Steps until `step`, reads the state back and checks it (`check` false: reads it back only,
  // for frequent samples between checks).
  // Returns false once the detector has judged the run unstable; no step is taken after that.
  bool advance_to(std::int64_t step, bool check = true);
  // Steps until `last`, reading the state back and checking it every `check_every` steps and at
  // `last` (64-bit counts: see run_steps), `after_check(step)` after each check; stops at the
  // first check that finds the run unstable (after its after_check). Returns stable(). Throws
  // InvalidInput for an interval below 1.
  bool run_to(std::int64_t last, std::int64_t check_every, const std::function<void(std::int64_t step)>& after_check);
  // From now on the run's time series is kept in `dir` (SeriesWriter, core/io.hpp): the current
  // state now and each state read back later, checked or not, that comes at least `min_steps`
  // steps after the last one written.
  void keep_series(const std::filesystem::path& dir, std::int64_t min_steps = 1);
  // The step at which simulated time reaches `t` (rounded up).
  std::int64_t step_at(double t) const;

  std::int64_t steps() const { return steps_; }
  double time() const { return static_cast<double>(steps_) * dt_; }
  const ParticleState& state() const { return state_; }
  const BatchTiming& timing() const { return timing_; }
  const StabilityVerdict& verdict() const { return detector_.verdict(); }
  // The metrics of the last state the detector checked (null after an unchecked advance_to, and
  // for a state with non-finite values, which has none that mean anything).
  const Metrics* metrics() const { return metrics_valid_ ? &metrics_ : nullptr; }
  bool stable() const { return detector_.verdict().stable; }
  const Scene& scene() const { return scene_; }
  Backend& backend() { return backend_; }
  // Simulated seconds per second of device time (0 before any step).
  double simulated_per_device_second() const;
  nlohmann::json timing_json() const;

  static constexpr int kMaxBatch = 1000;

 private:
  Backend& backend_;
  int max_batch_ = kMaxBatch;
  const StepObserver* observer_ = nullptr;
  Scene scene_;
  double dt_;
  std::int64_t steps_ = 0;
  ParticleState state_;
  BatchTiming timing_{0, 0.0, 0.0, 0.0, TimingSource::cpu};
  BlowUpDetector detector_;
  Metrics metrics_;
  bool metrics_valid_ = false;
  std::optional<SeriesWriter> series_;
  std::int64_t series_min_steps_ = 1, series_last_ = 0;
  bool check_state();
  bool step_until(std::int64_t last, std::int64_t check_every, bool check,
                  const std::function<void(std::int64_t step)>& after_check);
};

// How a figure (an error) changes with the resolution: for points of spacing dx (any order; sorted
// coarse to fine here), the observed order between successive resolutions,
// p = ln(e_coarse / e_fine) / ln(dx_coarse / dx_fine), and the first resolution from which it
// stops falling: the next finer one is not at least (1 - kStopFalling) lower. Non-finite values
// (a blown-up run) end the sequence's falling.
struct ConvergencePoint {
  double dx = 0.0;
  double value = 0.0;
};
inline constexpr double kStopFalling = 0.1;
nlohmann::json convergence_json(std::vector<ConvergencePoint> points);

// Provenance every results file carries: build, devices, the command line.
nlohmann::json provenance(const BackendPool& pool, const std::string& command);

// The backends of `names` that start here, in order; each that does not (no device, no
// GL_ARB_gl_spirv, ...) is reported in `skipped` and on `progress` (a study's progress: a line
// per run, "sph validate <study>: ...") rather than being fatal, since
// CI machines may lack one API. Throws Unsupported (naming every reason) when none of them starts.
std::vector<std::string> start_backends(const std::vector<std::string>& names, BackendPool& pool, Progress& progress,
                                        std::vector<std::string>& skipped);

}  // namespace sph::studies
