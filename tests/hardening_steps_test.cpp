// Step counts are 64-bit throughout: a run of more steps than an int holds is neither truncated
// (4294967296 steps became 0: an endless loop) nor negative (3e9 steps), and reaches exactly the
// count asked for, checked where asked. A backend that only counts makes billions of steps
// instant; Backend::step itself takes an int, so the batches must fit one.
#include <climits>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "core/backend.hpp"
#include "core/error.hpp"
#include "core/stepping.hpp"

namespace sph::test {
namespace {

class CountingBackend : public Backend {
 public:
  const DeviceInfo& device() const override { return info_; }
  void load(const SimConfig&, const ParticleState&, const Tuning&) override {}
  BatchTiming step(int k) override {
    batches.push_back(k);
    steps += k;
    return {k, 1e-9 * k, 0.0, 1e-9 * k, TimingSource::cpu};
  }
  ParticleState read_state() override { return {}; }
  NeighborMode active_neighbor_mode() const override { return NeighborMode::brute; }

  std::vector<int> batches;
  std::int64_t steps = 0;

 private:
  DeviceInfo info_;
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

}  // namespace
}  // namespace sph::test
