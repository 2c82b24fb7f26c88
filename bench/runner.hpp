#pragma once
// Runs the cases of a study as Google Benchmark benchmarks: one backend instance per API for the
// whole process, each case loaded once (outside any timed region), warmed up, its batch size
// calibrated, then timed in batches with the device time as the benchmark's manual time.
#include <chrono>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench/study.hpp"
#include "core/backend.hpp"
#include "core/metrics.hpp"
#include "core/run_support.hpp"

namespace sph::bench {

struct RunSettings {
  double batch_target_seconds = 0.020;  // a timed batch lasts at least this long on the device
  int max_batch_steps = 1 << 16;        // ... unless it would need more steps than this
  bool calibration = false;             // also run the calibration benchmark (below), first
  // --profile passes: after each measurement, its batch size again through Backend::profile,
  // reported as pass_ms/<pass>, gap_ms and profiled_ms_per_step counters (ms per step).
  bool profile_passes = false;
  // Settling, before each timed region that follows an idle gap of the device (host work: the
  // load, the read-back the blow-up detector checks): untimed batches keep the device busy for
  // at least settle_seconds of device time and on until the batch time stops falling (the last
  // kSettleWindow batches within kSettleTolerance of one another), at most kSettleCap times as
  // long; then the batch size doubles while a batch is shorter than the target. A GPU lowers its
  // clock in such gaps and raises it only under sustained load: a short timed region right after
  // one times the clock's ramp, not the kernels (results/h100/slow_state/README.md). Negative:
  // the default, 1 s on a hardware device and none on a software driver (a CPU's clock follows
  // its load within milliseconds).
  double settle_seconds = -1.0;
};

inline constexpr double kSettleDefaultSeconds = 1.0;  // on a hardware device
inline constexpr int kSettleWindow = 3;
inline constexpr double kSettleTolerance = 0.02;
inline constexpr double kSettleCap = 3.0;
// A device idle for less than this since its last batch is still at speed: no settling.
inline constexpr double kSettleIdleSeconds = 0.1;

// The calibration benchmark: a fixed CPU workload (the double-precision CPU reference, paper
// preset, dam_break, N = 1000, brute force, reloaded for every invocation so each one does the
// same work; one single-threaded copy per hardware thread, all at once) timed by the wall clock
// in the same process as the study. Its steps/s (all copies together) measures how much CPU work
// this machine does right now, so results from software drivers (CPU numbers) can be compared
// across runs and machines as ratios to it (scripts/perf_smoke.sh).
inline constexpr const char* kCalibrationName = "calibration/cpu_reference/dam_break/brute/n:1000";
// Its label, stored with a baseline: ratios to a calibration of another kind do not compare.
inline constexpr const char* kCalibrationLabel =
    "calibration: CPU reference, paper preset, N = 1000, brute, one single-threaded copy per hardware thread, wall clock";
// The number of copies: the hardware threads (at least one, at most 256).
inline unsigned calibration_copies() {
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1u : (n > 256 ? 256u : n);
}

class StudyRunner {
 public:
  // Creates every backend the study uses (throws sph::Error when one cannot start) and collects
  // backend validation/debug messages (printed on `progress` too) for its lifetime: any message
  // during a case fails that case. Progress lines (what runs, i of n, elapsed, estimated
  // remaining) go to `progress`.
  StudyRunner(Study study, const BackendMaker& make, RunSettings settings, std::ostream& progress);
  ~StudyRunner();
  StudyRunner(const StudyRunner&) = delete;
  StudyRunner& operator=(const StudyRunner&) = delete;

  const Study& study() const { return study_; }
  // Google Benchmark's custom context: each backend's API, device, driver and kind, build
  // provenance, the study. Key/value pairs in a stable order.
  std::vector<std::pair<std::string, std::string>> context() const;
  // Registers one benchmark per case (manual time, in Google Benchmark's default time unit).
  void register_benchmarks();
  // Runs case `index` for one Google Benchmark invocation (there are several per case: the
  // iteration-count trials and each repetition).
  void run_case(std::size_t index, benchmark::State& state);
  // The calibration benchmark's invocation (RunSettings::calibration).
  void run_calibration(benchmark::State& state);
  std::size_t error_entries() const { return error_entries_; }
  // Error entries of cases that failed (a blow-up, a lost or hung device, a validation message),
  // as opposed to configurations this device does not support (Unsupported, InvalidInput): the
  // sweep exits with code 1 when there are any.
  std::size_t failed_entries() const { return failed_entries_; }
  // Tears the backends down and returns how many validation/debug messages arrived outside every
  // case (while the backends started, between cases, at teardown): under --validate, like a
  // message inside a case, they make the sweep fail.
  std::size_t close();
  // Cases skipped because Ctrl-C stopped the sweep (interrupt_requested()).
  std::size_t skipped_by_interrupt() const { return skipped_by_interrupt_; }
  double elapsed_seconds() const { return progress_.elapsed_seconds(); }

 private:
  struct CaseState;
  struct Slot {
    std::unique_ptr<Backend> backend;
    std::optional<std::size_t> loaded;  // the case whose state the device holds
    std::optional<std::chrono::steady_clock::time_point> last_busy;  // when its last batch ended
  };
  // What settling did before one timed region (RunSettings::settle_seconds).
  struct Settling {
    int batches = 0;
    double device_seconds = 0.0;
    double first_ms_per_step = 0.0, last_ms_per_step = 0.0;
    bool settled = true;  // the batch time stopped falling before the cap
  };
  Settling settle(Backend& backend, Mode mode, CaseState& cs, Slot& slot);

  void prepare(std::size_t index, CaseState& cs, Slot& slot);
  BatchTiming run_batch(Backend& backend, Mode mode, int k);
  // Returns an error message, or empty after a valid measurement.
  std::string measure(std::size_t index, CaseState& cs, Slot& slot, benchmark::State& state);
  // After Ctrl-C, whether invocation `index` (kCalibrationIndex: the calibration) is skipped: the
  // case that ran when the interrupt came finishes its consecutive invocations, nothing else runs.
  bool skip_after_interrupt(std::size_t index, benchmark::State& state);

  Study study_;
  RunSettings settings_;
  std::map<std::string, Slot> slots_;
  std::vector<CaseState> cases_;
  Progress progress_;
  std::ostream& progress_stream_;
  std::set<std::string> warned_no_profile_;  // backends whose profile was unavailable (said once)
  MessageCollector messages_;  // after the slots: the backends go first (the destructor clears them)
  std::size_t error_entries_ = 0;
  std::size_t failed_entries_ = 0;
  std::size_t outside_messages_ = 0;
  static constexpr std::size_t kCalibrationIndex = static_cast<std::size_t>(-1);
  static constexpr std::size_t kNone = static_cast<std::size_t>(-2);
  std::size_t last_invoked_ = kNone;        // the case of the latest invocation
  std::optional<std::size_t> finishing_;    // after an interrupt: the case allowed to finish
  std::set<std::size_t> skipped_;           // cases skipped after an interrupt
  std::size_t skipped_by_interrupt_ = 0;
  std::vector<std::unique_ptr<Backend>> calibration_backends_;  // the CPU reference copies, created on first use
  bool calibration_started_ = false;
};

}  // namespace sph::bench
