#include "core/profiled_backend.hpp"

#include <chrono>
#include <utility>

#include "core/error.hpp"

namespace sph {

ProfiledBackend::ProfiledBackend(std::unique_ptr<Backend> inner) : inner_(std::move(inner)) {
  if (!inner_) throw Error("ProfiledBackend needs a backend");
}

void ProfiledBackend::load(const SimConfig& config, const ParticleState& initial, const Tuning& tuning) {
  inner_->load(config, initial, tuning);
  profile_ = PassProfile{};
}

BatchTiming ProfiledBackend::step(int k) {
  const auto start = std::chrono::steady_clock::now();
  const PassProfile batch = inner_->profile(k);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  accumulate(profile_, batch);
  // The host's own share is not separated from the wait here: the wall time stands for both.
  return BatchTiming{batch.steps, batch.device_seconds, wall, wall, batch.source};
}

PassProfile ProfiledBackend::take_profile() { return std::exchange(profile_, PassProfile{}); }

}  // namespace sph
