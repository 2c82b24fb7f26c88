// The velocity damping (SimParams::velocity_damping): its key's default and refusals; particles
// without neighbours falling under gravity and the drag, against the time stepping's exact sum
// (v += dt (g - rate v)) and the analytic terminal speed g / rate, on the CPU reference and every
// GPU-API backend in every neighbour mode; its power in the energy budget; a damped column against
// the CPU reference within BackendAgreement's bounds, and far from the undamped run; a rate of 0
// the run without the key, bit for bit. Any validation or debug message fails (StrictBackendTest).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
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

TEST(VelocityDampingRule, OffInEveryPresetAndBadValuesRefused) {
  for (const Preset preset : {Preset::paper, Preset::physical})
    for (const char* name : {"dam_break", "hydrostatic", "martin_moyce"}) {
      const Scene s = scene(name, preset, 500);
      EXPECT_FALSE(s.config->has_velocity_damping()) << name;
      EXPECT_EQ(s.config->velocity_damping, 0.0) << name;
    }
  const Scene damped = scene("hydrostatic", Preset::physical, 800, {{"velocity_damping", 12.3}});
  EXPECT_TRUE(damped.config->has_velocity_damping());
  EXPECT_EQ(damped.config->velocity_damping, static_cast<double>(12.3f));  // the kernels' float
  EXPECT_EQ(to_json(damped.config.params())["velocity_damping"], static_cast<double>(12.3f));
  auto refused = [](const Overrides& o, const std::string& what) {
    try {
      scene("hydrostatic", Preset::physical, 800, o);
      ADD_FAILURE() << "accepted " << what;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("velocity_damping"), std::string::npos) << e.what();
    }
  };
  refused({{"velocity_damping", -1.0}}, "a negative rate");
  refused({{"velocity_damping", "strong"}}, "a name");
  refused({{"velocity_damping", 1e30}}, "a rate whose step reverses the velocity");
  refused({{"velocity_damping", 1e-60}}, "a rate float rounds to 0");
  SimParams p;
  p.particles = 1;
  p.h = p.mass = p.rest_density = 1.0;
  p.dt = 0.01;
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(), 100.0}) {
    p.velocity_damping = bad;
    EXPECT_THROW(SimConfig{p}, InvalidInput) << bad;
  }
  p.velocity_damping = 99.0;  // rate dt 0.99: the step shrinks the velocity, never reverses it
  EXPECT_NO_THROW(SimConfig{p});
}

// Particles 3 h apart (no neighbours: each one's force is its own density times gravity), thrown
// sideways and falling: after n steps of v += dt (g - rate v), x += dt v each has the time
// stepping's exact velocity, which nears the terminal g / rate (analytic for the continuous drag).
constexpr double kG = 9.81;
constexpr double kDt = 1e-3;
constexpr double kRate = 40.0;  // 1/s: rate dt 0.04, a time constant of 25 steps
constexpr int kSteps = 200;     // 8 time constants: within 0.04 % of the terminal speed
constexpr double kThrow = 0.5;  // m/s along x at the start

SimParams drag_params(int dimension, std::int64_t n) {
  SimParams p;
  p.dimension = dimension;
  p.particles = n;
  p.box = {{-10.0, -10.0, -10.0}, {10.0, 10.0, 10.0}};
  if (dimension == 2) p.box.min.z = p.box.max.z = 0.0;
  p.h = 0.1;
  p.rest_density = 1000.0;
  p.mass = 1.0;
  p.stiffness = 100.0;
  p.viscosity = 0.01;
  p.gravity = {0.0, -kG, 0.0};
  p.dt = float_rounded(kDt);
  p.velocity_damping = float_rounded(kRate);
  p.wall_model = WallModel::clamp_all;
  p.kernels = KernelNormalization::dimension;
  p.pressure_form = PressureForm::symmetric;
  p.pressure_kernel = PressureKernel::wendland;
  return p;
}

ParticleState drag_state(int dimension, std::int64_t n) {
  ParticleState s;
  s.dimension = dimension;
  for (std::int64_t i = 0; i < n; ++i) {
    const double x = -1.5 + 0.3 * static_cast<double>(i % 11), y = 1.0 + 0.3 * static_cast<double>(i / 11) + 0.05 * (i % 2);
    s.position.push_back({float_rounded(x), float_rounded(y), dimension == 3 ? float_rounded(0.3 * (i % 3)) : 0.0});
  }
  s.velocity.assign(s.position.size(), glm::dvec3(kThrow, 0.0, 0.0));
  s.density.assign(s.position.size(), 1000.0);
  s.pressure.assign(s.position.size(), 0.0);
  return s;
}

// The time stepping's exact velocity and displacement after n steps (double), one axis.
struct Stepped {
  double v = 0.0, x = 0.0;
};
Stepped stepped(const SimParams& p, double v0, double a, int n) {
  Stepped s{v0, 0.0};
  for (int k = 0; k < n; ++k) {
    s.v += p.dt * (a - p.velocity_damping * s.v);
    s.x += p.dt * s.v;
  }
  return s;
}

TEST(VelocityDampingRule, TheSteppedVelocityNearsTheTerminalSpeedAndTheThrowDecays) {
  const SimParams p = drag_params(2, 1);
  // Each step multiplies the throw by 1 - rate dt: (1 - 0.04)^200 of it is left.
  EXPECT_NEAR(stepped(p, kThrow, 0.0, kSteps).v, kThrow * std::pow(1.0 - p.velocity_damping * p.dt, kSteps), 1e-15);
  // The fall nears g / rate = 0.245 m/s, as the continuous drag's v = (g / rate) (1 - exp(-rate t)).
  const double terminal = kG / p.velocity_damping;
  EXPECT_NEAR(-stepped(p, 0.0, -kG, kSteps).v, terminal * (1.0 - std::exp(-p.velocity_damping * kSteps * p.dt)),
              0.03 * terminal);
  EXPECT_NEAR(-stepped(p, 0.0, -kG, kSteps).v, terminal, 1e-3 * terminal);
}

// The energy budget (CPU reference): the damping's power is -rate sum m |v|^2, which for the
// particles above is the whole of K + U's rate besides the time stepping's own term: the
// step's change of K + U is dt times the rates at its start to first order in dt.
TEST(VelocityDampingRule, TheEnergyBudgetCarriesTheDampingsPower) {
  const SimParams p = drag_params(2, 33);
  const SimConfig config(p);
  ReferenceSolver solver(config, drag_state(2, 33));
  for (int n = 0; n < 50; ++n) {
    ReferenceSolver at(config, solver.state(), n);
    const ReferenceSolver::EnergyRates r = at.energy_rates();
    double expected = 0.0;
    for (const auto& v : solver.state().velocity) expected -= p.velocity_damping * p.mass * glm::dot(v, v);
    EXPECT_NEAR(r.damping, expected, 1e-12 * std::abs(expected)) << n;
    const double e0 = compute_metrics(config, solver.state()).total_energy;
    solver.step();
    const double change = compute_metrics(config, solver.state()).total_energy - e0;
    // K + U's rate is gravity's power plus the damping's; gravity's cancels U's rate.
    EXPECT_NEAR(change / p.dt, r.damping, 0.1 * std::abs(r.damping) + 33.0 * p.mass * kG * kG * p.dt) << n;
  }
  SimParams q = p;
  q.velocity_damping = 0.0;
  EXPECT_EQ(ReferenceSolver(SimConfig(q), solver.state(), 10).energy_rates().damping, 0.0);
}

class VelocityDamping : public StrictBackendTest, public ::testing::WithParamInterface<std::string> {};
class VelocityDampingApi : public VelocityDamping {};  // the GPU-API backends only

const std::vector<Overrides>& drag_modes() {
  static const std::vector<Overrides> modes = {
      {{"neighbor", "brute"}},
      {{"neighbor", "brute_tiled"}},
      {{"neighbor", "grid"}},
      {{"neighbor", "grid"}, {"deterministic", true}},
      {{"neighbor", "grid"}, {"neighbor_list", true}},
      {{"neighbor", "grid"}, {"continuity", true}},
  };
  return modes;
}

void apply(SimParams& p, const Overrides& o) {
  for (const auto& [key, value] : o) {
    if (key == "neighbor") p.neighbor_mode = parse_neighbor_mode(value.get<std::string>());
    else if (key == "deterministic") p.deterministic = value.get<bool>();
    else if (key == "neighbor_list") p.neighbor_list = value.get<bool>();
    else if (key == "continuity") p.density_model = DensityModel::continuity;
    else FAIL() << "unknown test key " << key;
  }
}

// Every backend (the CPU reference included) and neighbour mode in 2D, the grid and brute force in
// 3D (integrate.comp's damping is the same code in every mode; the modes differ in where it
// reads the state from): each particle's velocity is the stepped sum's, in float on the GPUs,
// and so is its displacement.
TEST_P(VelocityDamping, ThrownParticlesFollowTheSteppedDragInEveryMode) {
  auto backend = make_backend_or_skip(GetParam());
  if (!backend) return;
  const bool cpu = GetParam() == "cpu";
  for (const int dimension : {2, 3})
    for (const Overrides& m : drag_modes()) {
      if (dimension == 3 && m.size() > 1) continue;
      if (dimension == 3 && m.at("neighbor") == "brute_tiled") continue;
      SCOPED_TRACE(std::to_string(dimension) + "D " + nlohmann::json(m).dump());
      const std::int64_t n = 33;
      SimParams p = drag_params(dimension, n);
      apply(p, m);
      const SimConfig config(p);
      const ParticleState start = drag_state(dimension, n);
      backend->load(config, start);
      backend->step(kSteps);
      const ParticleState s = backend->read_state();
      const Stepped across = stepped(p, kThrow, 0.0, kSteps), down = stepped(p, 0.0, -kG, kSteps);
      double worst = 0.0;
      for (std::size_t i = 0; i < s.size(); ++i) {
        const double tol = cpu ? 1e-12 : 2e-6;
        ASSERT_NEAR(s.velocity[i].x, across.v, tol * kThrow) << i;
        ASSERT_NEAR(s.velocity[i].y, down.v, tol * kG / kRate) << i;
        ASSERT_NEAR(s.position[i].x - start.position[i].x, across.x, cpu ? 1e-12 : 1e-6) << i;
        ASSERT_NEAR(s.position[i].y - start.position[i].y, down.x, cpu ? 1e-12 : 1e-6) << i;
        worst = std::max(worst, std::abs(s.velocity[i].y - down.v));
      }
      std::printf("[ measured ] %s %dD %s: after %d steps v = (%.6f, %.6f) m/s (stepped sum), worst |error| %.3g m/s\n",
                  GetParam().c_str(), dimension, nlohmann::json(m).dump().c_str(), kSteps, across.v, down.v, worst);
    }
}

// The physical column from p = 0 under a drag of 50/s: against the reference after 1 and 100
// steps within BackendAgreement's bounds (1e-5 h, 1e-3 h), in three neighbour modes; the undamped
// run is far from it.
constexpr double kOneStepBound = 1e-5;
constexpr double kHundredStepBound = 1e-3;

TEST_P(VelocityDampingApi, AColumnFollowsTheReferenceAndTheDampingChangesIt) {
  auto backend = make_backend_or_skip(GetParam());
  if (!backend) return;
  for (const Overrides& m : {Overrides{{"neighbor", "grid"}}, Overrides{{"neighbor", "brute_tiled"}},
                             Overrides{{"neighbor", "grid"}, {"delta", 0.1}}}) {
    SCOPED_TRACE(nlohmann::json(m).dump());
    Overrides o = m;
    o["velocity_damping"] = 50.0;
    ASSERT_TRUE(scene("hydrostatic", Preset::physical, 800, o).config->has_velocity_damping());
    const auto [one, hundred, apart] = column_against_reference(*backend, o, m);
    std::printf("[ measured ] %s %s damped column N=800 against the reference: %.3g h after 1 step, %.3g h after 100; "
                "the undamped run %.3g h away\n",
                GetParam().c_str(), nlohmann::json(m).dump().c_str(), one.max_position_h, hundred.max_position_h,
                apart.max_position_h);
    EXPECT_LE(one.max_position_h, kOneStepBound);
    EXPECT_LE(hundred.max_position_h, kHundredStepBound);
    EXPECT_GT(apart.max_position_h, 10.0 * kHundredStepBound);
  }
}

// velocity_damping = 0 is no damping: the parameter block and constants are those without the
// key and the run is the same bit for bit (scripts/check_spec_off.sh: the specialised modules
// with it off are those before it existed).
TEST_P(VelocityDampingApi, ARateOfZeroIsTheRunWithoutTheKey) {
  auto backend = make_backend_or_skip(GetParam());
  if (!backend) return;
  expect_zero_is_the_run_without(*backend, "velocity_damping", 50.0, kernels::kSpecVelocityDamping,
                                 [](const kernels::Params& p) { return p.box_min[3]; });
}

std::string backend_name(const ::testing::TestParamInfo<std::string>& info) { return info.param; }
INSTANTIATE_TEST_SUITE_P(AllBackends, VelocityDamping, ::testing::ValuesIn(all_backends()), backend_name);
INSTANTIATE_TEST_SUITE_P(ApiBackends, VelocityDampingApi, ::testing::ValuesIn(api_backends()), backend_name);

}  // namespace
}  // namespace sph::test
