// The gravity ramp (SimParams::gravity_ramp): the factor against Adami, Hu & Adams's formula; its
// key's defaults and refusals; free fall under the ramp against the time stepping's exact sum and
// the ramp's analytic distance, on the CPU reference and every GPU-API backend in every neighbour
// mode (the kernels keep the ramp's clock in velocity.w, which the grid's sort must carry); a
// ramped column against the CPU reference within BackendAgreement's bounds, and far from the
// unramped run; a ramp of 0 the run without the key, bit for bit. Any validation or debug message
// fails (StrictBackendTest).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/io.hpp"
#include "core/metrics.hpp"
#include "core/reference_solver.hpp"
#include "kernels/kernels.hpp"
#include "tests/support.hpp"

namespace sph::test {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(GravityRampRule, TheFactorIsAdamiHuAdamssRampSmoothAtBothEnds) {
  SimParams p;
  p.gravity_ramp = 0.4;
  for (int k = 0; k <= 400; ++k) {
    const double t = 0.001 * k;
    // g (sin((t / T - 1/2) pi) + 1) / 2 for t < T (Adami et al. 2012), then g.
    const double adami = t < p.gravity_ramp ? 0.5 * (std::sin((t / p.gravity_ramp - 0.5) * kPi) + 1.0) : 1.0;
    EXPECT_NEAR(gravity_ramp_factor(p, t), adami, 1e-15) << t;
  }
  EXPECT_EQ(gravity_ramp_factor(p, 0.0), 0.0);
  EXPECT_NEAR(gravity_ramp_factor(p, 0.2), 0.5, 1e-15);
  EXPECT_EQ(gravity_ramp_factor(p, 0.4), 1.0);
  EXPECT_EQ(gravity_ramp_factor(p, 7.0), 1.0);
  // Smooth at both ends: the rate (pi / 2T) sin(pi t / T) vanishes there, so the factor departs
  // from 0 and arrives at 1 quadratically, as (pi e / 2T)^2.
  const double e = 1e-4, curvature = (kPi / (2.0 * p.gravity_ramp)) * (kPi / (2.0 * p.gravity_ramp));
  EXPECT_NEAR(gravity_ramp_factor(p, e) / (e * e), curvature, 1e-3 * curvature);
  EXPECT_NEAR((1.0 - gravity_ramp_factor(p, p.gravity_ramp - e)) / (e * e), curvature, 1e-3 * curvature);
  for (int k = 1; k <= 400; ++k) EXPECT_GE(gravity_ramp_factor(p, 0.001 * k), gravity_ramp_factor(p, 0.001 * (k - 1)));
  // No ramp: full gravity from the start.
  p.gravity_ramp = 0.0;
  EXPECT_EQ(gravity_ramp_factor(p, 0.0), 1.0);
}

TEST(GravityRampRule, OffInEveryPresetAndBadValuesRefused) {
  for (const Preset preset : {Preset::paper, Preset::physical})
    for (const char* name : {"dam_break", "hydrostatic", "martin_moyce"}) {
      const Scene s = scene(name, preset, 500);
      EXPECT_FALSE(s.config->has_gravity_ramp()) << name;
      EXPECT_EQ(s.config->gravity_ramp, 0.0) << name;
    }
  const Scene ramped = scene("hydrostatic", Preset::physical, 800, {{"gravity_ramp", 0.3}});
  EXPECT_TRUE(ramped.config->has_gravity_ramp());
  EXPECT_EQ(ramped.config->gravity_ramp, static_cast<double>(0.3f));  // the kernels' float
  EXPECT_EQ(to_json(ramped.config.params())["gravity_ramp"], static_cast<double>(0.3f));
  auto refused = [](const Overrides& o, const std::string& what) {
    try {
      scene("hydrostatic", Preset::physical, 800, o);
      ADD_FAILURE() << "accepted " << what;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("gravity_ramp"), std::string::npos) << e.what();
    }
  };
  refused({{"gravity_ramp", -0.1}}, "a negative ramp");
  refused({{"gravity_ramp", "long"}}, "a name");
  refused({{"gravity_ramp", 1e30}}, "more steps than the kernels count");  // ~2e33 steps of dt
  refused({{"gravity_ramp", 1e-60}}, "a ramp float rounds to 0");
  SimParams p;
  p.particles = 1;
  p.h = p.mass = p.rest_density = p.dt = 1.0;
  p.gravity_ramp = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(SimConfig{p}, InvalidInput);
  p.gravity_ramp = std::numeric_limits<double>::infinity();
  EXPECT_THROW(SimConfig{p}, InvalidInput);
  p.gravity_ramp = kMaxCountedSteps;  // exactly the steps the kernels count at dt = 1
  EXPECT_NO_THROW(SimConfig{p});
  p.gravity_ramp = kMaxCountedSteps + 1.0;
  EXPECT_THROW(SimConfig{p}, InvalidInput);
}

// Particles 3 h apart (no neighbours: each one's force is its own density times the ramped
// gravity) far from every wall, falling from rest: after n steps of the time stepping
// (v += dt a(t_k), x += dt v, t_k = k dt) each has fallen dt^2 g sum_{k < n} (n - k) s(t_k) exactly.
constexpr double kG = 9.81;
constexpr double kDt = 1e-3;
constexpr double kRamp = 0.04;       // 40 steps
constexpr int kRampSteps = 40;
constexpr int kFallSteps = 100;      // 0.1 s: the ramp's end and 60 steps of full gravity

SimParams fall_params(int dimension, std::int64_t n) {
  SimParams p;
  p.dimension = dimension;
  p.particles = n;
  p.box = {{-10.0, -10.0, -10.0}, {10.0, 10.0, 10.0}};
  if (dimension == 2) p.box.min.z = p.box.max.z = 0.0;
  p.h = 0.1;
  p.rest_density = 1000.0;
  p.mass = 1.0;
  p.stiffness = 100.0;
  p.viscosity = 0.01;  // on, so that the force pass reads the slot's velocity (and its w) as it does
  p.gravity = {0.0, -kG, 0.0};
  p.dt = float_rounded(kDt);
  p.gravity_ramp = float_rounded(kRamp);
  p.wall_model = WallModel::clamp_all;
  p.kernels = KernelNormalization::dimension;
  p.pressure_form = PressureForm::symmetric;
  p.pressure_kernel = PressureKernel::wendland;
  return p;
}

ParticleState fall_state(int dimension, std::int64_t n) {
  ParticleState s;
  s.dimension = dimension;
  for (std::int64_t i = 0; i < n; ++i) {
    // A row in x, every other particle higher, 3 h apart: each its own grid cell, none in range.
    const double x = -1.5 + 0.3 * static_cast<double>(i % 11), y = 1.0 + 0.3 * static_cast<double>(i / 11) + 0.05 * (i % 2);
    s.position.push_back({float_rounded(x), float_rounded(y), dimension == 3 ? float_rounded(0.3 * (i % 3)) : 0.0});
  }
  s.velocity.assign(s.position.size(), glm::dvec3(0.0));
  s.density.assign(s.position.size(), 1000.0);  // the continuity density's start (ignored otherwise)
  s.pressure.assign(s.position.size(), 0.0);
  return s;
}

// The time stepping's exact fall after n steps (double), and the ramp's analytic distance:
// integral over [0, t] of v, v(t) = g (t - (T / pi) sin(pi t / T)) / 2 for t < T; after T,
// x(T) + v(T) (t - T) + g (t - T)^2 / 2 with x(T) = g T^2 (1/4 - 1/pi^2), v(T) = g T / 2.
double stepped_fall(const SimParams& p, int n) {
  double v = 0.0, y = 0.0;
  for (int k = 0; k < n; ++k) {
    v += p.dt * kG * gravity_ramp_factor(p, k * p.dt);
    y += p.dt * v;
  }
  return y;
}
double analytic_fall(double T, double t) {
  if (t < T) return 0.5 * kG * (0.5 * t * t + (T / kPi) * (T / kPi) * (std::cos(kPi * t / T) - 1.0));
  const double xT = kG * T * T * (0.25 - 1.0 / (kPi * kPi)), vT = 0.5 * kG * T;
  return xT + vT * (t - T) + 0.5 * kG * (t - T) * (t - T);
}

TEST(GravityRampRule, TheSteppedFallIsTheRampsAnalyticDistanceToFirstOrderInDt) {
  const SimParams p = fall_params(2, 1);
  for (const int n : {20, 40, 100}) {
    const double t = n * p.dt;
    // Symplectic Euler falls dt/2 ahead of the continuous motion: g t dt / 2 at most.
    EXPECT_NEAR(stepped_fall(p, n), analytic_fall(p.gravity_ramp, t), 0.5 * kG * t * p.dt) << n;
  }
  // The ramp's own effect on the distance is far larger than that: 0.017 m against 5e-4 m after 100 steps.
  const double t = kFallSteps * p.dt;
  EXPECT_GT(0.5 * kG * t * t - analytic_fall(p.gravity_ramp, t), 30.0 * 0.5 * kG * t * p.dt);
}

// The energy accounting under a ramp (CPU reference, the free fall above): the metrics' potential
// is full gravity's, so K + U falls while the ramp lasts by the work the withheld part of gravity
// does not do, EnergyRates::gravity_ramp = (s - 1) sum m g . v; the acting gravity's power is
// s times full gravity's. For particles without neighbours a step of the time stepping changes
// K + U by exactly dt times that rate at the step's start plus symplectic Euler's own term,
// m dt^2 |g|^2 (s^2 / 2 - s) a particle (from v' = v + dt s g, x' = x + dt v'), so the sum of
// both over the run is the change, to rounding; the blow-up detector, which sees that energy
// fall, never flags the run.
TEST(GravityRampRule, TheEnergyBudgetCarriesWhatTheRampWithholds) {
  const SimParams p = fall_params(2, 33);
  const SimConfig config(p);
  const ParticleState start = fall_state(2, 33);
  ReferenceSolver solver(config, start);
  BlowUpDetector detector(config);
  ASSERT_TRUE(detector.check(0, start));
  const double e0 = compute_metrics(config, start).total_energy;
  double withheld = 0.0, stepping = 0.0;
  const double g2 = glm::dot(p.gravity, p.gravity);
  for (int n = 0; n <= kFallSteps; ++n) {
    ReferenceSolver at(config, solver.state(), n);  // a solver made from the state at step n
    ASSERT_EQ(at.steps(), n);
    const ReferenceSolver::EnergyRates r = at.energy_rates();
    double full = 0.0;
    for (const auto& v : solver.state().velocity) full += p.mass * glm::dot(v, p.gravity);
    const double s = gravity_ramp_factor(p, n * p.dt);
    EXPECT_NEAR(r.gravity, s * full, 1e-12 * (1.0 + std::abs(full)));
    EXPECT_NEAR(r.gravity_ramp, (s - 1.0) * full, 1e-12 * (1.0 + std::abs(full)));
    if (n == kFallSteps) break;
    withheld += p.dt * r.gravity_ramp;
    stepping += 33.0 * p.mass * p.dt * p.dt * g2 * (0.5 * s * s - s);
    solver.step();
    ASSERT_TRUE(detector.check(n + 1, solver.state())) << detector.verdict().message;
  }
  const double fall = compute_metrics(config, solver.state()).total_energy - e0;
  std::printf("[ measured ] 33 particles, 100 steps: K + U changed by %.6f J: the ramp's rate %.6f J, the time "
              "stepping %.6f J\n", fall, withheld, stepping);
  EXPECT_LT(withheld, 0.0);
  EXPECT_NEAR(fall, withheld + stepping, 1e-9 * std::abs(fall));
  // Without the ramp nothing is withheld: the rate is 0 and K + U keeps (to the time stepping).
  SimParams q = p;
  q.gravity_ramp = 0.0;
  EXPECT_EQ(ReferenceSolver(SimConfig(q), solver.state(), 10).energy_rates().gravity_ramp, 0.0);
}

class GravityRamp : public StrictBackendTest, public ::testing::WithParamInterface<std::string> {};
class GravityRampApi : public GravityRamp {};  // the GPU-API backends only

struct Mode {
  const char* label;
  Overrides extra;  // applied to the parameters below (neighbour mode and options)
};

void apply(SimParams& p, const Mode& m) {
  for (const auto& [key, value] : m.extra) {
    if (key == "neighbor") p.neighbor_mode = parse_neighbor_mode(value.get<std::string>());
    else if (key == "deterministic") p.deterministic = value.get<bool>();
    else if (key == "neighbor_list") p.neighbor_list = value.get<bool>();
    else if (key == "grid_pack") p.grid_pack = value.get<bool>();
    else if (key == "grid_prune") p.grid_prune = value.get<bool>();
    else if (key == "grid_block") p.grid_block = value.get<std::uint32_t>();
    else if (key == "continuity") p.density_model = DensityModel::continuity;
    else if (key == "gate") {
      // A gate far right of the particles (never reached) shares the step count: the clock must
      // still advance one step a step.
      p.gate_x = 9.0;
      p.gate_speed = 1.0;
    } else if (key == "tile_split") p.tile_split = value.get<std::uint32_t>();
    else FAIL() << "unknown test key " << key;
  }
}

const std::vector<Mode>& fall_modes() {
  static const std::vector<Mode> modes = {
      {"brute", {{"neighbor", "brute"}}},
      {"brute_tiled", {{"neighbor", "brute_tiled"}}},
      {"brute_tiled split 4", {{"neighbor", "brute_tiled"}, {"tile_split", 4}}},
      {"grid", {{"neighbor", "grid"}}},
      {"grid deterministic", {{"neighbor", "grid"}, {"deterministic", true}}},
      {"grid neighbour_list", {{"neighbor", "grid"}, {"neighbor_list", true}}},
      {"grid grid_pack prune block 4", {{"neighbor", "grid"}, {"grid_pack", true}, {"grid_prune", true}, {"grid_block", 4}}},
      {"grid continuity", {{"neighbor", "grid"}, {"continuity", true}}},
      {"brute continuity", {{"neighbor", "brute"}, {"continuity", true}}},
      {"grid with a gate", {{"neighbor", "grid"}, {"gate", true}}},
  };
  return modes;
}

// Every backend (the CPU reference included), every neighbour mode and grid option, 2D and 3D:
// each particle falls the stepped sum's distance, in float on the GPUs (measured on lavapipe
// and llvmpipe: at most 9.8e-8 m of 0.0318 m, where the unramped fall is 0.0495 m), mid-ramp
// and after it.
TEST_P(GravityRamp, FreeFallTravelsTheRampsDistanceInEveryMode) {
  auto backend = make_backend_or_skip(GetParam());
  if (!backend) return;
  const bool cpu = GetParam() == "cpu";
  for (const int dimension : {2, 3})
    for (const Mode& m : fall_modes()) {
      SCOPED_TRACE(std::to_string(dimension) + "D " + m.label);
      const std::int64_t n = 33;
      SimParams p = fall_params(dimension, n);
      apply(p, m);
      const SimConfig config(p);
      const ParticleState start = fall_state(dimension, n);
      backend->load(config, start);
      double worst = 0.0;
      int done = 0;
      for (const int target : {kRampSteps / 2, kRampSteps, kFallSteps}) {
        backend->step(target - done);
        done = target;
        const ParticleState s = backend->read_state();
        const double expected = stepped_fall(p, target);
        for (std::size_t i = 0; i < s.size(); ++i) {
          const double fell = start.position[i].y - s.position[i].y;
          worst = std::max(worst, std::abs(fell - expected));
          ASSERT_NEAR(fell, expected, cpu ? 1e-12 : 1e-6 + 2e-5 * expected) << "particle " << i << " after " << target;
          EXPECT_EQ(s.position[i].x, start.position[i].x);  // no neighbours: straight down
        }
      }
      std::printf("[ measured ] %s %dD %s: fell %.6f m in %d steps (stepped sum), worst |error| %.3g m; unramped %.6f m\n",
                  GetParam().c_str(), dimension, m.label, stepped_fall(p, kFallSteps), kFallSteps, worst,
                  0.5 * kG * p.dt * p.dt * kFallSteps * (kFallSteps + 1));
    }
}

// The physical column from p = 0 (the ringing study's start) under a ramp that ends at step 98:
// against the reference after 1 and 100 steps within BackendAgreement's bounds (1e-5 h, 1e-3 h;
// measured on lavapipe and llvmpipe 3.7e-8 h and at most 9.7e-6 h), in each neighbour mode and
// with delta-SPH's continuity density; and the unramped run is far from it.
constexpr double kOneStepBound = 1e-5;
constexpr double kHundredStepBound = 1e-3;

TEST_P(GravityRampApi, AColumnFollowsTheReferenceAndTheRampChangesIt) {
  auto backend = make_backend_or_skip(GetParam());
  if (!backend) return;
  const std::vector<Mode> modes = {{"grid", {{"neighbor", "grid"}}},
                                   {"brute", {{"neighbor", "brute"}}},
                                   {"brute_tiled", {{"neighbor", "brute_tiled"}}},
                                   {"grid neighbour_list", {{"neighbor", "grid"}, {"neighbor_list", true}}},
                                   {"grid delta-SPH", {{"neighbor", "grid"}, {"delta", 0.1}}}};
  for (const Mode& m : modes) {
    SCOPED_TRACE(m.label);
    Overrides o = m.extra;
    o["gravity_ramp"] = 0.05;
    ASSERT_TRUE(scene("hydrostatic", Preset::physical, 800, o).config->has_gravity_ramp());
    // Against the same run without the ramp: the column has fallen under full gravity from the start.
    const auto [one, hundred, apart] = column_against_reference(*backend, o, m.extra);
    std::printf("[ measured ] %s %s ramped column N=800 against the reference: %.3g h after 1 step, %.3g h after 100; "
                "the unramped run %.3g h away\n",
                GetParam().c_str(), m.label, one.max_position_h, hundred.max_position_h, apart.max_position_h);
    EXPECT_LE(one.max_position_h, kOneStepBound);
    EXPECT_LE(hundred.max_position_h, kHundredStepBound);
    // Measured 0.022 h (the unramped column has fallen onto its floor rows): 10 times the bound.
    EXPECT_GT(apart.max_position_h, 10.0 * kHundredStepBound);
  }
}

// gravity_ramp = 0 is no ramp: the program's parameter block and constants are those without the
// key (gravity.w 0, the ramp's constant off) and the run is the same bit for bit. (That the
// specialised modules with the ramp off are those before the ramp existed: scripts/check_spec_off.sh.)
TEST_P(GravityRampApi, ARampOfZeroIsTheRunWithoutTheKey) {
  auto backend = make_backend_or_skip(GetParam());
  if (!backend) return;
  expect_zero_is_the_run_without(*backend, "gravity_ramp", 0.05, kernels::kSpecGravityRamp,
                                 [](const kernels::Params& p) { return p.gravity[3]; });
}

std::string backend_name(const ::testing::TestParamInfo<std::string>& info) { return info.param; }
INSTANTIATE_TEST_SUITE_P(AllBackends, GravityRamp, ::testing::ValuesIn(all_backends()), backend_name);
INSTANTIATE_TEST_SUITE_P(ApiBackends, GravityRampApi, ::testing::ValuesIn(api_backends()), backend_name);

}  // namespace
}  // namespace sph::test
