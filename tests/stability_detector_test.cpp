// The blow-up detector's rules (core/metrics.hpp), against runs and states
// whose verdict is known independently:
//   - the paper's own Table I run at N = 20000 moves particles up to 0.98 h per step while the
//     energy falls: bounded, a warning, not a blow-up;
//   - a time step far above the stable one is flagged on every backend, with the reason and the
//     step worked out below;
//   - a move over 0.9 h is a blow-up exactly when the speed exceeds twice the energy's bound;
//   - without gravity the energy criterion has a floor, so a block at rest is not flagged for
//     rounding, while an injected motion above the floor still is.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "core/metrics.hpp"
#include "core/reference_solver.hpp"
#include "studies/run.hpp"
#include "tests/support.hpp"

namespace sph {
namespace {

TEST(StabilityDetector, PapersOwnTimeStepAtTwentyThousandIsBoundedNotABlowUp) {
  const Scene s = test::scene("dam_break", Preset::paper, 20000, {{"neighbor", "grid"}});
  ASSERT_EQ(s.config->dt, static_cast<double>(1e-4f));
  ReferenceSolver solver(s.config, s.initial);
  BlowUpDetector detector(s.config);
  ASSERT_TRUE(detector.check(0, s.initial));
  for (int k = 1; k <= 260; ++k) {
    solver.step();
    if (k % 10 == 0) detector.check(k, solver.state());
  }
  const StabilityVerdict& v = detector.verdict();
  std::printf("[ measured ] paper dam_break N=20000, 260 steps: largest sampled move %.3f h/step; %s\n",
              v.max_step_move_h, v.warning.c_str());
  EXPECT_TRUE(v.stable) << v.message;
  // The case is exercised: past the 0.9 h limit (0.96 at 225, 0.98 at 250), but never at more
  // than the free-fall speed over the box (0.99 h per step).
  EXPECT_GT(v.max_step_move_h, 0.9);
  EXPECT_LT(v.max_step_move_h, 1.0);
  EXPECT_NE(v.warning.find("bounded, not a blow-up"), std::string::npos) << v.warning;
}

// One particle of the paper's N = 20000 dam break given a speed: 0.9 h per step is 180 m/s; the
// energy bound is sqrt(2 g L + 2 e0) = 213.7 m/s (free fall over the 2-high box, plus the
// equation of state's energy of the compressed lattice), so the limit is 427 m/s.
TEST(StabilityDetector, AFastMoveIsABlowUpOnlyBeyondTwiceTheEnergysSpeedBound) {
  const Scene s = test::scene("dam_break", Preset::paper, 20000);
  const double bound = speed_bound(s.config, s.initial);
  EXPECT_NEAR(bound, 213.7, 0.5);
  auto judge = [&](double speed) {
    BlowUpDetector d(s.config);
    EXPECT_TRUE(d.check(0, s.initial));
    ParticleState moved = s.initial;
    moved.velocity[0] = {0.0, -speed, 0.0};
    d.check(7, moved);
    return d.verdict();
  };
  const StabilityVerdict fast = judge(300.0);  // 1.5 h per step, within 2 x bound
  EXPECT_TRUE(fast.stable) << fast.message;
  EXPECT_NEAR(fast.max_step_move_h, 1.5, 1e-6);
  EXPECT_NE(fast.warning.find("at step 7"), std::string::npos) << fast.warning;
  const StabilityVerdict blown = judge(450.0);  // 2.25 h per step, above 2 x bound
  EXPECT_FALSE(blown.stable);
  EXPECT_EQ(blown.reason, BlowUp::fast_move);
  EXPECT_EQ(blown.step, 7);
  // Under the strict rule (factor 0) the first is a blow-up too.
  DetectorLimits strict;
  strict.fast_speed_factor = 0.0;
  BlowUpDetector d(s.config, strict);
  ASSERT_TRUE(d.check(0, s.initial));
  ParticleState moved = s.initial;
  moved.velocity[0] = {0.0, -300.0, 0.0};
  EXPECT_FALSE(d.check(7, moved));
  EXPECT_EQ(d.verdict().reason, BlowUp::fast_move);
}

// A resting block with no gravity: E0 is only the lattice's small equation-of-state energy. The
// floor (the mass falling 1 % of the 2 m box height under standard gravity) keeps rounding-level
// changes from counting as growth; moving everything at 0.5 m/s (kinetic energy 0.125 J per kg,
// above 10 % of the floor's 0.196 J per kg) is still growth.
TEST(StabilityDetector, EnergyCriterionHasAFloorWithoutGravity) {
  SceneSpec spec = find_builtin_scene("hydrostatic");
  const Scene s = build_scene(spec, Preset::physical, 800, {{"gravity", 0.0}, {"neighbor", "grid"}});
  auto judge = [&](double speed) {
    BlowUpDetector d(s.config);
    EXPECT_TRUE(d.check(0, s.initial)) << d.verdict().message;
    ParticleState moved = s.initial;
    for (auto& v : moved.velocity) v = {speed, 0.0, 0.0};
    d.check(1, moved);
    return d.verdict();
  };
  EXPECT_TRUE(judge(0.05).stable);
  const StabilityVerdict grown = judge(0.5);
  EXPECT_FALSE(grown.stable);
  EXPECT_EQ(grown.reason, BlowUp::energy_growth) << grown.message;
  // A real run: the block at rest without gravity stays judged stable for 300 steps.
  ReferenceSolver solver(s.config, s.initial);
  BlowUpDetector d(s.config);
  ASSERT_TRUE(d.check(0, s.initial));
  for (int k = 1; k <= 300; ++k) {
    solver.step();
    if (k % 50 == 0) {
      EXPECT_TRUE(d.check(k, solver.state())) << d.verdict().message;
    }
  }
}

// A deliberately unstable run on every backend: the physical Martin & Moyce dam break (N = 300)
// at 30 times its CFL time step, checked after every step. The lattice starts at rest density,
// so step 1 is free fall (g dt^2 = 0.02 h); the compression it leaves meets a time step of
// dt c / h = 6.8 (no sound wave resolved), and step 2 throws a particle 2.3 h at 21 m/s, above
// twice the speed the column's energy allows (14 m/s): `fast_move` at step 2, the same on every
// backend (measured on the CPU reference, lavapipe and llvmpipe).
class StabilityHugeTimeStep : public test::StrictBackendTest, public ::testing::WithParamInterface<std::string> {};

TEST_P(StabilityHugeTimeStep, IsFlaggedWithTheReasonAndTheStep) {
  auto backend = test::make_backend_or_skip(GetParam());
  if (!backend) GTEST_SKIP() << "no " << GetParam() << " device here";
  const Scene normal = test::scene("martin_moyce", Preset::physical, 300);
  const Scene huge = test::scene("martin_moyce", Preset::physical, 300,
                                 {{"dt", 30.0 * normal.config->dt}, {"neighbor", "grid"}});
  studies::SimulationRun run(*backend, huge);
  for (int k = 1; k <= 10 && run.stable(); ++k) run.advance_to(k);
  const StabilityVerdict& v = run.verdict();
  std::printf("[ measured ] %s martin_moyce N=300 at 30 x dt: %s\n", GetParam().c_str(), v.message.c_str());
  EXPECT_FALSE(v.stable);
  EXPECT_EQ(v.reason, BlowUp::fast_move) << v.message;
  EXPECT_EQ(v.step, 2);
  // The same scene at its own dt passes those steps.
  studies::SimulationRun calm(*backend, test::scene("martin_moyce", Preset::physical, 300, {{"neighbor", "grid"}}));
  for (int k = 1; k <= 10; ++k) EXPECT_TRUE(calm.advance_to(k)) << calm.verdict().message;
}

INSTANTIATE_TEST_SUITE_P(AllBackends, StabilityHugeTimeStep, ::testing::ValuesIn(test::all_backends()),
                         [](const auto& param_info) { return param_info.param; });

}  // namespace
}  // namespace sph
