#include "studies/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"

namespace sph::studies {

Backend& BackendPool::get(const std::string& name) {
  auto it = backends_.find(name);
  if (it == backends_.end()) it = backends_.emplace(name, make_(name)).first;
  return *it->second;
}

std::vector<std::string> start_backends(const std::vector<std::string>& names, BackendPool& pool, Progress& progress,
                                        std::vector<std::string>& skipped) {
  std::vector<std::string> started, failed;
  for (const auto& name : names) {
    try {
      pool.get(name);
      started.push_back(name);
    } catch (const Error& e) {
      failed.push_back(cat(name, ": ", e.what()));
    }
  }
  if (started.empty() && !names.empty()) {
    std::string why;
    for (const auto& f : failed) why += (why.empty() ? "" : "; ") + f;
    throw Unsupported(cat("none of the backends asked for can run here (", why, ")"));
  }
  for (const auto& f : failed) progress.line("skipping " + f);
  skipped.insert(skipped.end(), failed.begin(), failed.end());
  return started;
}

nlohmann::json BackendPool::devices() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, backend] : backends_) j[name] = to_json(backend->device());
  return j;
}

Variant parse_variant(const std::string& text) {
  Variant v;
  const auto colon = text.find(':');
  v.label = text.substr(0, colon);
  if (v.label.empty()) throw InvalidInput(cat("variant '", text, "': expected label:key=value;key=value"));
  if (colon == std::string::npos) return v;
  std::string rest = text.substr(colon + 1);
  std::size_t start = 0;
  while (start <= rest.size()) {
    const auto end = std::min(rest.find(';', start), rest.size());
    const std::string item = rest.substr(start, end - start);
    if (!item.empty()) {
      try {
        parse_override(item, v.overrides);
      } catch (const InvalidInput& e) {
        throw InvalidInput(cat("variant '", v.label, "': ", e.what()));
      }
    }
    start = end + 1;
  }
  return v;
}

nlohmann::json to_json(const Variant& v) { return {{"label", v.label}, {"overrides", nlohmann::json(v.overrides)}}; }

SimulationRun::SimulationRun(Backend& backend, Scene scene, DetectorLimits limits, const Tuning& tuning)
    : backend_(backend), scene_(std::move(scene)), dt_(scene_.config->dt), state_(scene_.initial),
      detector_(scene_.config, scene_.started_outside, limits) {
  backend_.load(scene_.config, scene_.initial, tuning);
  check_state();
}

void SimulationRun::set_batching(int max_batch, const StepObserver* observer) {
  max_batch_ = max_batch;
  observer_ = observer;
}

bool SimulationRun::check_state() {
  // A state with non-finite values has no meaningful metrics; the detector reports it first.
  bool finite = true;
  for (std::size_t i = 0; i < state_.size() && finite; ++i)
    for (int a = 0; a < 3; ++a)
      finite = finite && std::isfinite(state_.position[i][a]) && std::isfinite(state_.velocity[i][a]);
  metrics_valid_ = finite;
  if (!finite) return detector_.check(steps_, state_);
  metrics_ = compute_metrics(scene_.config, state_);
  return detector_.check(steps_, state_, &metrics_);
}

void SimulationRun::keep_series(const std::filesystem::path& dir, std::int64_t min_steps) {
  series_.emplace(dir, dt_);
  series_min_steps_ = std::max<std::int64_t>(min_steps, 1);
  series_last_ = steps_;
  series_->write(steps_, state_);
}

std::int64_t SimulationRun::step_at(double t) const {
  // The tolerance keeps t = k dt (up to rounding) at step k rather than k + 1.
  return static_cast<std::int64_t>(std::ceil(t / dt_ - 1e-9));
}

bool SimulationRun::advance_to(std::int64_t step, bool check) {
  return step_until(step, step - steps_, check, {});
}

bool SimulationRun::run_to(std::int64_t last, std::int64_t check_every,
                           const std::function<void(std::int64_t)>& after_check) {
  if (check_every <= 0) throw InvalidInput(cat("the check interval must be positive (got ", check_every, ")"));
  return step_until(last, check_every, true, after_check);
}

bool SimulationRun::step_until(std::int64_t last, std::int64_t check_every, bool check,
                               const std::function<void(std::int64_t)>& after_check) {
  if (!stable()) return false;
  if (last <= steps_) return true;
  const std::int64_t start = steps_;
  accumulate(timing_, run_steps(
                          backend_, last - start, check_every,
                          [&](std::int64_t done) {
                            steps_ = start + done;
                            state_ = backend_.read_state();
                            metrics_valid_ = false;
                            if (series_ && steps_ - series_last_ >= series_min_steps_) {
                              series_->write(steps_, state_);
                              series_last_ = steps_;
                            }
                            const bool stable_now = check ? check_state() : true;
                            if (after_check) after_check(steps_);
                            return stable_now;
                          },
                          observer_, max_batch_));
  return stable();
}

double SimulationRun::simulated_per_device_second() const {
  return timing_.device_seconds > 0.0 ? time() / timing_.device_seconds : 0.0;
}

nlohmann::json SimulationRun::timing_json() const {
  return {{"steps", timing_.steps},
          {"simulated_seconds", time()},
          {"device_seconds", timing_.device_seconds},
          {"cpu_seconds", timing_.cpu_seconds},
          {"wall_seconds", timing_.wall_seconds},
          {"source", to_string(timing_.source)},
          {"simulated_per_device_second", simulated_per_device_second()}};
}

nlohmann::json convergence_json(std::vector<ConvergencePoint> points) {
  std::sort(points.begin(), points.end(), [](const auto& a, const auto& b) { return a.dx > b.dx; });
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json list = nlohmann::json::array(), orders = nlohmann::json::array();
  for (const auto& q : points) list.push_back({{"dx", q.dx}, {"value", num(q.value)}});
  nlohmann::json stops = nullptr;
  bool falling = points.size() >= 2;
  for (std::size_t i = 1; i < points.size(); ++i) {
    const ConvergencePoint& a = points[i - 1];
    const ConvergencePoint& b = points[i];
    const double order = std::log(a.value / b.value) / std::log(a.dx / b.dx);
    orders.push_back({{"from_dx", a.dx}, {"to_dx", b.dx}, {"order", num(order)}});
    const bool fell = std::isfinite(a.value) && std::isfinite(b.value) && b.value <= (1.0 - kStopFalling) * a.value;
    if (!fell) {
      falling = false;
      if (stops.is_null()) stops = a.dx;
    }
  }
  return {{"points", list},
          {"observed_order", orders},
          {"falling_throughout", falling},
          {"stops_falling_at_dx", stops},
          {"rule", "stops falling at dx: the next finer resolution is not at least 10 % lower"}};
}

nlohmann::json provenance(const BackendPool& pool, const std::string& command) {
  const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return {{"git_commit", git_commit()},
          {"build_type", build_type()},
          {"date", date},
          {"command", command},
          {"devices", pool.devices()}};
}

}  // namespace sph::studies
