#include "core/stepping.hpp"

#include <algorithm>

#include "core/error.hpp"
#include "core/format.hpp"

namespace sph {

BatchTiming run_steps(Backend& backend, std::int64_t steps, std::int64_t check_every,
                      const std::function<bool(std::int64_t)>& check, const StepObserver* observer, int max_batch) {
  if (steps <= 0) throw InvalidInput(cat("step count must be positive (got ", steps, ")"));
  if (check_every <= 0) throw InvalidInput(cat("the check interval must be positive (got ", check_every, ")"));
  BatchTiming total{0, 0.0, 0.0, 0.0, TimingSource::cpu};
  for (std::int64_t done = 0; done < steps;) {
    // The next check, computed without overflow for counts near the 64-bit limit.
    const std::int64_t until = steps - done <= check_every ? steps : done + check_every;
    while (done < until) {
      std::int64_t limit = std::max(1, max_batch);
      if (observer && observer->batch_limit) limit = std::clamp<std::int64_t>(observer->batch_limit(), 1, limit);
      const int k = static_cast<int>(std::min<std::int64_t>(limit, until - done));
      accumulate(total, backend.step(k));
      done += k;
      if (observer && observer->after_batch) observer->after_batch(done);
    }
    if (!check(done)) break;
  }
  return total;
}

}  // namespace sph
