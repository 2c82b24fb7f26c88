// The validation studies at low resolution (studies/), with bounds that a broken
// solver fails:
//   - Martin & Moyce on the CPU reference at N = 400: the front against the experiment (RMS and
//     every point), monotone, starting at the column's edge; the GPU backends' fronts follow the
//     reference's;
//   - the hydrostatic column in 2D and 3D meets the goals (mean density deviation < 1 %, layer
//     profile error < 5 % of rho0 g H), and the paper's pressure form, which carries about
//     2.5 rho0 g (H - y), fails the same measure;
//   - the cost study's Pareto marking, on points worked out by hand.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include <gtest/gtest.h>

#include "studies/cost.hpp"
#include "studies/dam_break.hpp"
#include "studies/hydrostatic.hpp"
#include "tests/support.hpp"

namespace sph {
namespace {

using namespace studies;

const Variant kDefault{"default", {{"neighbor", "grid"}}};

TEST(ValidationDamBreak, MartinMoyceFrontAtLowResolution) {
  BackendPool pool(registry_backends({}));
  const SceneSpec spec = find_builtin_scene("martin_moyce");
  const DamBreakRun r = run_dam_break(pool.get("cpu"), spec, 400, kDefault, {}, {}, 3.5, 0.05);
  std::ostringstream points;
  for (std::size_t k = 0; k < r.error_neighbors.T.size(); ++k)
    points << " T " << r.error_neighbors.T[k] << ": " << r.error_neighbors.relative[k] * 100.0 << " %;";
  std::printf("[ measured ] martin_moyce N=400 (cpu): front RMS error %.2f %% (neighbours), %.2f %% (99.5th "
              "percentile);%s\n",
              r.error_neighbors.rms * 100.0, r.error_percentile.rms * 100.0, points.str().c_str());
  ASSERT_TRUE(r.verdict.stable) << r.verdict.message;
  ASSERT_EQ(r.error_neighbors.points, 5);  // T = 0.832 ... 3.345
  // Measured 10.9 % / 12.4 % (behind, most at T = 3.3: the coarse lattice's viscosity; see
  // studies/README.md). A solver without
  // the pressure force, with the wrong gravity or time scale, misses the points by far more.
  EXPECT_LT(r.error_neighbors.rms, 0.15);
  EXPECT_LT(r.error_percentile.rms, 0.15);
  for (const double e : r.error_neighbors.relative) {
    EXPECT_GT(e, -0.20);
    EXPECT_LT(e, 0.25);
  }
  // The front starts at the column's last lattice column (n columns centred in the width a) and
  // only advances: the percentile front by less than a spacing back between samples; the
  // neighbour front by less than two (when the tip particle loses a neighbour the front passes to
  // the next one behind it: measured 1.06 spacings once under the asan build's arithmetic).
  const double columns = std::floor(r.a / r.spacing + 1e-9);
  EXPECT_NEAR(r.curve.front().Z_neighbors, 0.5 * (1.0 + (columns - 1.0) * r.spacing / r.a), 1e-6);
  for (std::size_t k = 1; k < r.curve.size(); ++k) {
    EXPECT_GT(r.curve[k].Z_neighbors, r.curve[k - 1].Z_neighbors - 2.0 * r.spacing / r.a) << "T " << r.curve[k].T;
    EXPECT_GT(r.curve[k].Z_percentile, r.curve[k - 1].Z_percentile - r.spacing / r.a) << "T " << r.curve[k].T;
  }
  EXPECT_GT(r.curve.back().T, 3.49);
}

class ValidationDamBreakApi : public test::StrictBackendTest, public ::testing::WithParamInterface<std::string> {};

// Up to T = 1.5 (650 steps at N = 400) the GPU fronts and errors follow the double-precision
// reference: the float arithmetic moves particles by far less than a spacing.
TEST_P(ValidationDamBreakApi, FrontFollowsTheReference) {
  auto backend = test::make_backend_or_skip(GetParam());
  if (!backend) GTEST_SKIP() << "no " << GetParam() << " device here";
  BackendPool pool(registry_backends({}));
  const SceneSpec spec = find_builtin_scene("martin_moyce");
  const DamBreakRun ref = run_dam_break(pool.get("cpu"), spec, 400, kDefault, {}, {}, 1.5, 0.1);
  const DamBreakRun gpu = run_dam_break(*backend, spec, 400, kDefault, {}, {}, 1.5, 0.1);
  ASSERT_TRUE(gpu.verdict.stable) << gpu.verdict.message;
  ASSERT_EQ(gpu.curve.size(), ref.curve.size());
  for (std::size_t k = 0; k < ref.curve.size(); ++k) {
    EXPECT_NEAR(gpu.curve[k].T, ref.curve[k].T, 1e-9);
    EXPECT_NEAR(gpu.curve[k].Z_neighbors, ref.curve[k].Z_neighbors, 0.01) << "T = " << ref.curve[k].T;
    EXPECT_NEAR(gpu.curve[k].Z_percentile, ref.curve[k].Z_percentile, 0.01) << "T = " << ref.curve[k].T;
  }
  EXPECT_NEAR(gpu.error_neighbors.rms, ref.error_neighbors.rms, 0.005);
}

INSTANTIATE_TEST_SUITE_P(ApiBackends, ValidationDamBreakApi, ::testing::ValuesIn(test::api_backends()),
                         [](const auto& param_info) { return param_info.param; });

HydrostaticResult hydrostatic(const char* scene, std::int64_t n, double settle_alpha, double settle_time,
                              const Overrides& variant = {}) {
  BackendPool pool(registry_backends({}));
  HydrostaticSettings s;
  s.variant = {"test", variant};
  s.extra = {{"neighbor", "grid"}};
  s.settle_alpha = settle_alpha;
  s.settle_time = settle_time;
  const HydrostaticResult r = run_hydrostatic(pool.get("cpu"), find_builtin_scene(scene), n, s);
  std::printf("[ measured ] %s N=%lld (cpu, %s/%s/%s): density deviation mean %.3f %% (max %.3f %%), profile "
              "error %.2f %% of rho0 g H over layers (%.2f %% per particle), slope %.3f rho0 g\n",
              scene, static_cast<long long>(n), r.config.value("wall_model", "").c_str(),
              r.config.value("pressure_form", "").c_str(), r.config.value("pressure_kernel", "").c_str(),
              r.density_dev_mean_pct, r.density_dev_max_pct, r.layer_profile_error * 100.0, r.profile_error * 100.0,
              r.pressure_slope);
  return r;
}

// 2D: 800 particles, settled for 1.5 s at alpha 1 (about 65 sound crossings, the slowest mode
// damped by e^-2), then held at the preset's alpha 0.05. Measured: 0.32 % mean deviation, 3.5 %
// layer profile error, slope 1.04.
TEST(ValidationHydrostatic, Column2DMeetsTheGoals) {
  const HydrostaticResult r = hydrostatic("hydrostatic", 800, 1.0, 1.5);
  ASSERT_TRUE(r.verdict.stable) << r.verdict.message;
  // 40 x 20 particles at 0.05 m in a 2 m wide box, each of volume m / rho0 = dx^2 / 1.0146 (the
  // lattice's kernel sum, core/presets.hpp)
  EXPECT_NEAR(r.depth, 1.0 / 1.0146128, 1e-6);
  EXPECT_GT(r.interior, 600);
  EXPECT_LT(r.density_dev_mean_pct, 1.0);
  EXPECT_LT(r.layer_profile_error, 0.05);
  EXPECT_GT(r.pressure_slope, 0.95);
  EXPECT_LT(r.pressure_slope, 1.12);
  EXPECT_TRUE(r.meets_goals());
}

// The same measure fails the paper's pressure force with the spiky gradient and clamped walls
// (the physical preset's earlier pressure form): pressure about 2.5 times the hydrostatic once settled.
TEST(ValidationHydrostatic, PapersPressureFormFailsTheProfileGoal) {
  const HydrostaticResult r = hydrostatic("hydrostatic", 800, 1.0, 1.5,
                                          {{"pressure_form", "paper_mean"}, {"pressure_kernel", "spiky"},
                                           {"wall_model", "clamp_all"}});
  ASSERT_TRUE(r.verdict.stable) << r.verdict.message;
  EXPECT_GT(r.layer_profile_error, 0.3);  // measured 51 %
  EXPECT_GT(r.pressure_slope, 1.5);         // measured 1.85 (2.5 once fully settled)
  EXPECT_FALSE(r.meets_goals());
}

// 3D: 1000 particles (10 x 10 x 10 at 0.1 m), settled 1.5 s at alpha 1. Measured: 0.38 % mean
// deviation, 2.3 % layer profile error, slope 1.03.
TEST(ValidationHydrostatic, Column3DMeetsTheGoals) {
  const HydrostaticResult r = hydrostatic("hydrostatic_3d", 1000, 1.0, 1.5);
  ASSERT_TRUE(r.verdict.stable) << r.verdict.message;
  EXPECT_NEAR(r.depth, 1.0 / 1.0097752, 1e-6);  // the 3D lattice's kernel sum
  EXPECT_LT(r.density_dev_mean_pct, 1.0);
  EXPECT_LT(r.layer_profile_error, 0.05);
  EXPECT_GT(r.pressure_slope, 0.95);
  EXPECT_LT(r.pressure_slope, 1.12);
}

TEST(ValidationCost, ParetoFrontByHand) {
  auto point = [](double speed, double error, bool stable = true) {
    CostPoint p;
    p.simulated_per_second = speed;
    p.front_error = error;
    p.verdict.stable = stable;
    return p;
  };
  // (speed, error): a (1, 0.10) and b (2, 0.05) -> b dominates a; c (3, 0.08) is faster than b
  // but worse: both on the front; d (4, 0.01) unstable never; e (0.5, 0.01) the most accurate.
  std::vector<CostPoint> pts = {point(1, 0.10), point(2, 0.05), point(3, 0.08), point(4, 0.01, false),
                                point(0.5, 0.01), point(2, kNaN)};
  mark_pareto(pts, &CostPoint::front_error, &CostPoint::pareto_front);
  EXPECT_FALSE(pts[0].pareto_front);
  EXPECT_TRUE(pts[1].pareto_front);
  EXPECT_TRUE(pts[2].pareto_front);
  EXPECT_FALSE(pts[3].pareto_front);
  EXPECT_TRUE(pts[4].pareto_front);
  EXPECT_FALSE(pts[5].pareto_front);
}

// The cost study hands its points to the caller as they come (cost.json is rewritten after each,
// so a stopped sweep keeps them): once per point, in order, marked partial until the end, each
// call's Pareto marks those of its points alone. A tiny sweep on the CPU reference.
TEST(ValidationCost, EveryPointIsHandedOnAsItComes) {
  BackendPool pool(registry_backends({}));
  Progress progress(std::cerr, "sph validate cost");
  CostSettings s;
  s.backends = {"cpu"};
  s.neighbours = {"grid"};
  s.particles = {200};
  s.cfls = {0.5, 1.0};
  s.T_end = 0.9;
  s.T_agreement = 0.3;
  s.default_neighbour = "grid";
  s.default_cfl = 0.5;
  s.default_particles = 200;
  std::vector<CostStudy> seen;
  const CostStudy done = run_cost_study(s, pool, progress, [&](const CostStudy& so_far) { seen.push_back(so_far); });
  ASSERT_TRUE(done.complete);
  ASSERT_EQ(seen.size(), done.points.size());
  for (std::size_t k = 0; k < seen.size(); ++k) {
    EXPECT_FALSE(seen[k].complete);
    ASSERT_EQ(seen[k].points.size(), k + 1);
    EXPECT_EQ(seen[k].points.back().cfl, done.points[k].cfl);
    EXPECT_EQ(seen[k].points.back().simulated_per_second, done.points[k].simulated_per_second);
  }
  // The first call's lone stable point is on its own front; the last call is the final study.
  if (seen.front().points.front().verdict.stable) {
    EXPECT_TRUE(seen.front().points.front().pareto_front);
  }
  for (std::size_t k = 0; k < done.points.size(); ++k)
    EXPECT_EQ(seen.back().points[k].pareto_front, done.points[k].pareto_front);
  EXPECT_EQ(to_json(done).at("complete"), true);
  EXPECT_EQ(to_json(seen.front()).at("complete"), false);
}

TEST(ValidationDamBreak, FrontErrorInterpolatesAtTheExperimentalPoints) {
  // A simulated front exactly 10 % ahead of a straight line through the first two points:
  // linear in T, so the interpolation is exact where the line is exact.
  std::vector<FrontSample> curve;
  const auto& e = martin_moyce_experiment();
  for (double T = 0.0; T <= 3.5 + 1e-9; T += 0.05) curve.push_back({T, 1.1 * (1.0 + 0.5 * T), 1.0 + 0.5 * T});
  const FrontError err = front_error(curve, FrontDefinition::percentile);
  ASSERT_EQ(err.points, 5);
  for (int k = 0; k < 5; ++k) {
    const double z = 1.0 + 0.5 * e[static_cast<std::size_t>(k)].T;
    EXPECT_NEAR(err.simulation[static_cast<std::size_t>(k)], z, 1e-12);
    EXPECT_NEAR(err.relative[static_cast<std::size_t>(k)], (z - e[static_cast<std::size_t>(k)].Z) / e[static_cast<std::size_t>(k)].Z, 1e-12);
  }
  const FrontError ahead = front_error(curve, FrontDefinition::neighbors);
  for (int k = 0; k < 5; ++k)
    EXPECT_NEAR(ahead.simulation[static_cast<std::size_t>(k)], 1.1 * (1.0 + 0.5 * e[static_cast<std::size_t>(k)].T), 1e-12);
  // Points beyond the simulated range are left out.
  curve.resize(30);  // up to T = 1.45
  EXPECT_EQ(front_error(curve, FrontDefinition::percentile).points, 2);
}

}  // namespace
}  // namespace sph
