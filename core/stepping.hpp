#pragma once
// A long run on a backend: 64-bit step counts throughout, batches no larger than one
// Backend::step call takes (an int), the state checked at chosen intervals.
#include <cstdint>
#include <functional>
#include <limits>

#include "core/backend.hpp"

namespace sph {

// The largest batch one Backend::step call is given.
inline constexpr int kMaxBatchSteps = std::numeric_limits<int>::max();

// Watches a run between batches (progress output): `batch_limit` caps the next batch (at least
// 1), `after_batch` sees the steps done so far after every batch.
struct StepObserver {
  std::function<std::int64_t()> batch_limit;
  std::function<void(std::int64_t done)> after_batch;
};

// Runs `steps` steps in batches of at most `max_batch` (and of the observer's limit), calling
// `check(done)` (done: the steps so far) after every `check_every` steps and after the last;
// stops early when check returns false. Returns the batches' timings summed. Throws
// InvalidInput for a count below 1. SimulationRun (studies/run.hpp) runs a simulation on it.
BatchTiming run_steps(Backend& backend, std::int64_t steps, std::int64_t check_every,
                      const std::function<bool(std::int64_t done)>& check, const StepObserver* observer = nullptr,
                      int max_batch = kMaxBatchSteps);

}  // namespace sph
