#include "core/run_support.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "core/format.hpp"

namespace sph {

BackendMaker registry_backends(const BackendOptions& options) {
  return [options](const std::string& name) { return BackendRegistry::instance().create(name, options); };
}

MessageCollector::MessageCollector(Echo echo) : echo_(std::move(echo)) {
  set_message_sink([this](const std::string& m) {
    std::lock_guard lock(mutex_);
    messages_.push_back(m);
    ++count_;
    if (echo_) echo_(m);
  });
}

MessageCollector::~MessageCollector() { set_message_sink({}); }

std::vector<std::string> MessageCollector::take() {
  std::lock_guard lock(mutex_);
  return std::exchange(messages_, {});
}

std::size_t MessageCollector::count() {
  std::lock_guard lock(mutex_);
  return count_;
}

std::string clock_text(double seconds) {
  const auto s = static_cast<long long>(std::llround(std::max(0.0, seconds)));
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%lld:%02lld", s / 60, s % 60);
  return buf;
}

Progress::Progress(std::ostream& out, std::string prefix, std::size_t total)
    : out_(out), prefix_(std::move(prefix)), total_(total) {}

void Progress::line(const std::string& text) { out_ << prefix_ << ": " << text << std::endl; }

double Progress::elapsed_seconds() const {
  return start_ ? std::chrono::duration<double>(std::chrono::steady_clock::now() - *start_).count() : 0.0;
}

void Progress::begin(const std::string& name) {
  if (!start_) start_ = std::chrono::steady_clock::now();
  const double elapsed = elapsed_seconds();
  const std::size_t done = started_++;
  const std::string estimate =
      done == 0 ? "estimate after the first case"
                : cat("~", clock_text(elapsed / static_cast<double>(done) * static_cast<double>(total_ - done)), " left");
  line(cat("[", started_, "/", total_, "] ", name, "  (elapsed ", clock_text(elapsed), ", ", estimate, ")"));
}

}  // namespace sph
