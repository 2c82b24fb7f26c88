#pragma once
// Progress of a long `sph run` on stderr: steps done, steps/s and the time left, at most once a
// second. On a terminal the line is rewritten in place and cleared at the end; elsewhere (with
// --progress) every update is a line of its own.
#include <chrono>
#include <cstdint>
#include <cstdio>

namespace sph::cli {

class ProgressLine {
 public:
  using Clock = std::chrono::steady_clock;

  ProgressLine(std::FILE* out, std::int64_t total_steps, bool terminal);
  // The next batch's size: about a quarter second of steps at the rate seen so far (one step
  // at first, growing at most fourfold a batch), so that updates come about once a second.
  std::int64_t batch_limit();
  // Called after every batch; prints when a second has passed since the last line (or start).
  void update(std::int64_t done);
  // On a terminal, clears the line so that what follows starts on a clean one.
  void finish();
  int lines_printed() const { return lines_; }

 private:
  std::FILE* out_;
  std::int64_t total_;
  bool terminal_;
  Clock::time_point start_;
  Clock::time_point last_print_;
  std::int64_t done_ = 0;
  std::int64_t last_limit_ = 1;
  int lines_ = 0;
};

}  // namespace sph::cli
