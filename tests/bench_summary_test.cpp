// sph-bench's closing summary (bench/summary.hpp): the geometric mean of the steps/s ratios of
// each backend pair over the configurations both measured, computed here by hand; the clock
// warning; the best configuration by particle updates per second; and the entry taken from
// Google Benchmark's runs (median of the repetitions, clock from the label, errors dropped).
#include <cmath>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bench/summary.hpp"

namespace sph::bench {
namespace {

SummaryEntry entry(const std::string& backend, const std::string& config, double steps_per_s, double n,
                   const std::string& clock = "gpu_timestamp") {
  return {backend, config, steps_per_s, steps_per_s * n, clock};
}

// The number after `prefix` in the first line that has it.
double number_after(const std::vector<std::string>& lines, const std::string& prefix) {
  for (const auto& l : lines)
    if (const auto at = l.find(prefix); at != std::string::npos) return std::stod(l.substr(at + prefix.size()));
  ADD_FAILURE() << "no line with '" << prefix << "'";
  return NAN;
}

TEST(BenchSummary, GeometricMeanOverMatchingEntriesAndBestPerBackend) {
  const std::vector<SummaryEntry> entries = {
      entry("vulkan", "dam_break/brute/n:5000/wg:128/mode:compute", 800, 5000),
      entry("opengl", "dam_break/brute/n:5000/wg:128/mode:compute", 400, 5000),    // ratio 2
      entry("vulkan", "dam_break/brute/n:20000/wg:128/mode:compute", 240, 20000),
      entry("opengl", "dam_break/brute/n:20000/wg:128/mode:compute", 30, 20000),   // ratio 8
      entry("vulkan", "dam_break/grid/n:20000/wg:128/mode:compute", 5000, 20000),  // no OpenGL twin
      entry("opengl", "dam_break/brute/n:60000/wg:128/mode:compute", 50, 60000),   // no Vulkan twin
  };
  const auto lines = summary_lines({"vulkan", "opengl"}, entries);
  ASSERT_EQ(lines.size(), 3u) << ::testing::PrintToString(lines);
  EXPECT_NE(lines[0].find("vulkan/opengl steps/s ratio, geometric mean over 2 matching entries"), std::string::npos)
      << lines[0];
  EXPECT_NEAR(number_after(lines, "matching entries: "), std::sqrt(2.0 * 8.0), 1e-2);  // 4, not the mean 5
  EXPECT_NE(lines[0].find("(range 2x to 8x)"), std::string::npos) << lines[0];
  EXPECT_NE(lines[1].find("best vulkan (most particle updates/s): dam_break/grid/n:20000/wg:128/mode:compute, 5000 "
                          "steps/s, 1e+08 particle updates/s"),
            std::string::npos)
      << lines[1];
  // 50 steps/s at N = 60000 (3e6 updates/s) beats 400 at 5000 (2e6): updates, not steps, decide.
  EXPECT_NE(lines[2].find("best opengl (most particle updates/s): dam_break/brute/n:60000/"), std::string::npos)
      << lines[2];
  for (const auto& l : lines) EXPECT_EQ(l.find("warning"), std::string::npos) << l;
}

TEST(BenchSummary, MixedClocksAreWarnedAbout) {
  const std::vector<SummaryEntry> entries = {
      entry("vulkan", "a/brute/n:100/wg:128/mode:compute", 300, 100, "gpu_timestamp"),
      entry("opengl", "a/brute/n:100/wg:128/mode:compute", 100, 100, "wall"),
      entry("vulkan", "a/brute/n:200/wg:128/mode:compute", 300, 200, "gpu_timestamp"),
      entry("opengl", "a/brute/n:200/wg:128/mode:compute", 100, 200, "gpu_timestamp"),
  };
  const auto lines = summary_lines({"vulkan", "opengl"}, entries);
  ASSERT_GE(lines.size(), 2u);
  EXPECT_NEAR(number_after(lines, "matching entries: "), 3.0, 1e-9);
  EXPECT_NE(lines[1].find("warning: 1 of these 2 ratios compare different clocks (vulkan timed by GPU timestamps, "
                          "opengl by the wall clock)"),
            std::string::npos)
      << lines[1];
}

TEST(BenchSummary, NoCommonConfigurationNoRatioLine) {
  const auto lines = summary_lines({"vulkan", "opengl"}, {entry("vulkan", "x/brute/n:1/wg:1/mode:compute", 10, 1)});
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].rfind("summary: best vulkan", 0), 0u) << lines[0];
}

benchmark::BenchmarkReporter::Run run(const std::string& name, double steps_per_s, const std::string& label) {
  benchmark::BenchmarkReporter::Run r;
  r.run_name.function_name = name;
  r.run_type = benchmark::BenchmarkReporter::Run::RT_Iteration;
  r.counters["steps_per_s"] = benchmark::Counter(steps_per_s);
  r.counters["particle_updates_per_s"] = benchmark::Counter(steps_per_s * 1000);
  r.report_label = label;
  return r;
}

TEST(BenchSummary, EntryFromRunsIsTheMedianRepetitionWithItsClock) {
  const std::string name = "opengl/dam_break/brute/n:1000/wg:128/mode:compute";
  const std::string label = "timing:wall_clock_fallback clock:wall neighbour:brute";
  std::vector<benchmark::BenchmarkReporter::Run> runs = {run(name, 30, label), run(name, 10, label), run(name, 20, label)};
  auto mean = run(name, 999, label);  // an aggregate: not a repetition
  mean.run_type = benchmark::BenchmarkReporter::Run::RT_Aggregate;
  runs.push_back(mean);
  const auto e = summary_entry(runs);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->backend, "opengl");
  EXPECT_EQ(e->config, "dam_break/brute/n:1000/wg:128/mode:compute");
  EXPECT_DOUBLE_EQ(e->steps_per_s, 20.0);
  EXPECT_DOUBLE_EQ(e->particle_updates_per_s, 20000.0);
  EXPECT_EQ(e->clock, "wall");

  runs[1].error_occurred = true;  // a failed repetition makes the entry no timing
  EXPECT_FALSE(summary_entry(runs).has_value());
  EXPECT_FALSE(summary_entry({run("calibration/cpu_reference/dam_break/brute/n:1000", 5, "")}).has_value());
}

}  // namespace
}  // namespace sph::bench
