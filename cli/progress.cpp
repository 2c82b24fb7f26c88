#include "cli/progress.hpp"

#include <algorithm>
#include <cmath>

#include "core/run_support.hpp"

namespace sph::cli {

namespace {

constexpr double kPrintInterval = 1.0;   // seconds between lines, at least
constexpr double kBatchSeconds = 0.25;   // the batch length aimed at

double seconds_between(ProgressLine::Clock::time_point a, ProgressLine::Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

ProgressLine::ProgressLine(std::FILE* out, std::int64_t total_steps, bool terminal)
    : out_(out), total_(total_steps), terminal_(terminal), start_(Clock::now()), last_print_(start_) {}

std::int64_t ProgressLine::batch_limit() {
  const double elapsed = seconds_between(start_, Clock::now());
  std::int64_t limit = 1;
  if (done_ > 0 && elapsed > 0.0) {
    const double rate = static_cast<double>(done_) / elapsed;
    limit = static_cast<std::int64_t>(std::clamp(rate * kBatchSeconds, 1.0, 4.0 * static_cast<double>(last_limit_)));
  }
  last_limit_ = limit;
  return limit;
}

void ProgressLine::update(std::int64_t done) {
  done_ = done;
  const Clock::time_point now = Clock::now();
  if (done >= total_ || seconds_between(last_print_, now) < kPrintInterval) return;
  last_print_ = now;
  const double elapsed = seconds_between(start_, now);
  const double rate = elapsed > 0.0 ? static_cast<double>(done) / elapsed : 0.0;
  std::fprintf(out_, "%ssph run: step %lld of %lld (%.1f %%), %.4g steps/s, ETA ", terminal_ ? "\r" : "",
               static_cast<long long>(done), static_cast<long long>(total_),
               100.0 * static_cast<double>(done) / static_cast<double>(total_), rate);
  std::fputs(clock_text(rate > 0.0 ? static_cast<double>(total_ - done) / rate : 0.0).c_str(), out_);
  std::fputs(terminal_ ? "\033[K" : "\n", out_);
  std::fflush(out_);
  ++lines_;
}

void ProgressLine::finish() {
  if (terminal_ && lines_ > 0) {
    std::fputs("\r\033[K", out_);
    std::fflush(out_);
  }
}

}  // namespace sph::cli
