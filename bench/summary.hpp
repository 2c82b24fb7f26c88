#pragma once
// The lines a user can quote at the end of a sweep: for each pair of backends, the geometric
// mean of their steps/s ratio over the configurations both measured, and each backend's best
// configuration. Pure: unit-tested on made-up entries (tests/bench_summary_test.cpp).
#include <optional>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

namespace sph::bench {

struct SummaryEntry {
  std::string backend;
  std::string config;            // the benchmark's name without its backend (scene/neighbour/n:N/...)
  double steps_per_s = 0.0;      // the median over repetitions
  double particle_updates_per_s = 0.0;
  std::string clock;             // "gpu_timestamp" or "wall"
};

// The entry of one benchmark from the runs Google Benchmark reports for it (its repetitions, then
// any aggregates): the median of the repetitions' steps_per_s and particle_updates_per_s, the
// clock from the label's clock:<name>. None for the calibration, an error entry or no timing.
std::optional<SummaryEntry> summary_entry(const std::vector<benchmark::BenchmarkReporter::Run>& runs);

// `backends` gives the pairs' order (first over second). Pairs with no configuration in common
// get no line; a pair whose matching entries were timed by different clocks gets a warning line.
std::vector<std::string> summary_lines(const std::vector<std::string>& backends,
                                       const std::vector<SummaryEntry>& entries);

}  // namespace sph::bench
