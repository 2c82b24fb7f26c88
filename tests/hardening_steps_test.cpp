// Step counts are 64-bit throughout: a run of more steps than an int holds is neither truncated
// (4294967296 steps became 0: an endless loop) nor negative (3e9 steps), and reaches exactly the
// count asked for, checked where asked. A backend that only counts makes billions of steps
// instant; Backend::step itself takes an int, so the batches must fit one. `sph run` runs on
// SimulationRun::run_to, which steps through run_steps: both are checked here.
#include <climits>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "core/backend.hpp"
#include "core/error.hpp"
#include "core/stepping.hpp"
#include "studies/run.hpp"
#include "tests/support.hpp"

namespace sph::test {
namespace {

// Counts steps and hands back the loaded state unchanged, until `nan_from` steps (if set): from
// there on the first particle's position is NaN, a blow-up for the detector.
class CountingBackend : public Backend {
 public:
  const DeviceInfo& device() const override { return info_; }
  void load(const SimConfig&, const ParticleState& initial, const Tuning&) override { loaded_ = initial; }
  BatchTiming step(int k) override {
    batches.push_back(k);
    steps += k;
    return {k, 1e-9 * k, 0.0, 1e-9 * k, TimingSource::cpu};
  }
  ParticleState read_state() override {
    ParticleState s = loaded_;
    if (nan_from > 0 && steps >= nan_from && !s.position.empty()) s.position[0].x = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  NeighborMode active_neighbor_mode() const override { return NeighborMode::brute; }

  std::vector<int> batches;
  std::int64_t steps = 0;
  std::int64_t nan_from = 0;

 private:
  DeviceInfo info_;
  ParticleState loaded_;
};

TEST(HardeningSteps, ARunBeyondTheIntRangeReachesExactlyItsCountInIntSizedBatches) {
  for (const std::int64_t total : {std::int64_t{4294967296}, std::int64_t{3000000000}, std::int64_t{4294967301}}) {
    SCOPED_TRACE(total);
    CountingBackend backend;
    std::vector<std::int64_t> checks;
    const BatchTiming t = run_steps(backend, total, total, [&](std::int64_t done) {
      checks.push_back(done);
      return true;
    });
    EXPECT_EQ(backend.steps, total);
    EXPECT_EQ(t.steps, total) << "the reported count is the count run";
    EXPECT_EQ(checks, std::vector<std::int64_t>{total}) << "checked once, at the end";
    for (const int k : backend.batches) {
      EXPECT_GT(k, 0);
      EXPECT_LE(k, INT_MAX);
    }
    EXPECT_DOUBLE_EQ(t.device_seconds, 1e-9 * static_cast<double>(total));
  }
}

TEST(HardeningSteps, ChecksComeAtEveryIntervalAndAtTheEndAndCanStopTheRun) {
  CountingBackend backend;
  std::vector<std::int64_t> checks;
  const std::int64_t every = std::int64_t{3} << 31;  // beyond the int range too
  const std::int64_t total = 2 * every + 5;
  run_steps(backend, total, every, [&](std::int64_t done) {
    checks.push_back(done);
    return true;
  });
  EXPECT_EQ(checks, (std::vector<std::int64_t>{every, 2 * every, total}));
  EXPECT_EQ(backend.steps, total);

  // The check returning false (a blow-up) ends the run there.
  CountingBackend stopped;
  checks.clear();
  const BatchTiming t = run_steps(stopped, 1000, 100, [&](std::int64_t done) {
    checks.push_back(done);
    return done < 300;
  });
  EXPECT_EQ(checks, (std::vector<std::int64_t>{100, 200, 300}));
  EXPECT_EQ(stopped.steps, 300);
  EXPECT_EQ(t.steps, 300);
}

TEST(HardeningSteps, ACountNearTheLimitDoesNotOverflowTheNextCheck) {
  // done + every would overflow int64 here; the run must still end at the count.
  CountingBackend backend;
  std::vector<std::int64_t> checks;
  const std::int64_t total = (std::int64_t{1} << 33) + 7;
  run_steps(backend, total, INT64_MAX, [&](std::int64_t done) {
    checks.push_back(done);
    return true;
  });
  EXPECT_EQ(checks, std::vector<std::int64_t>{total});
  EXPECT_EQ(backend.steps, total);
}

TEST(HardeningSteps, CountsBelowOneAreRefused) {
  CountingBackend backend;
  EXPECT_THROW(run_steps(backend, 0, 1, [](std::int64_t) { return true; }), InvalidInput);
  EXPECT_THROW(run_steps(backend, 10, 0, [](std::int64_t) { return true; }), InvalidInput);
  EXPECT_TRUE(backend.batches.empty());
}

// sph run's loop: a SimulationRun batching as sph run does (one batch per check, as large as
// Backend::step takes) reaches a count beyond the int range exactly, checks the state read back
// at every interval and at the end, and stops at the check that finds a blow-up.
TEST(HardeningSteps, ASimulationRunChecksAtEveryIntervalBeyondTheIntRangeAndStopsAtABlowUp) {
  const Scene s = scene("dam_break", Preset::paper, 64);
  CountingBackend backend;
  studies::SimulationRun run(backend, s);
  run.set_batching(kMaxBatchSteps);
  const std::int64_t every = std::int64_t{3} << 31;
  const std::int64_t total = 2 * every + 5;
  std::vector<std::int64_t> checks;
  EXPECT_TRUE(run.run_to(total, every, [&](std::int64_t step) {
    checks.push_back(step);
    EXPECT_EQ(run.steps(), step);
    EXPECT_NE(run.metrics(), nullptr) << "a finite state is checked with its metrics";
  }));
  EXPECT_EQ(checks, (std::vector<std::int64_t>{every, 2 * every, total}));
  EXPECT_EQ(backend.steps, total);
  EXPECT_EQ(run.timing().steps, total);
  for (const int k : backend.batches) {
    EXPECT_GT(k, 0);
    EXPECT_LE(k, INT_MAX);
  }

  // A NaN from step 250 on: the check at 300 finds it and the run stops there.
  CountingBackend blowing;
  blowing.nan_from = 250;
  studies::SimulationRun blown(blowing, s);
  checks.clear();
  EXPECT_FALSE(blown.run_to(1000, 100, [&](std::int64_t step) { checks.push_back(step); }));
  EXPECT_EQ(checks, (std::vector<std::int64_t>{100, 200, 300}));
  EXPECT_EQ(blowing.steps, 300);
  EXPECT_EQ(blown.verdict().reason, BlowUp::non_finite);
  EXPECT_EQ(blown.verdict().step, 300);
  EXPECT_EQ(blown.metrics(), nullptr) << "no metrics for a state with non-finite values";
  EXPECT_THROW(blown.run_to(2000, 0, {}), InvalidInput);
  // The studies' default: batches of at most SimulationRun::kMaxBatch.
  CountingBackend studied;
  studies::SimulationRun sampled(studied, s);
  EXPECT_TRUE(sampled.advance_to(2500));
  EXPECT_EQ(studied.batches, (std::vector<int>{1000, 1000, 500}));
}

}  // namespace
}  // namespace sph::test
