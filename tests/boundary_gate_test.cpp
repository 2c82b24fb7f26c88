// The dam-break gate (SimParams::gate_x, gate_speed): the rule itself against hand-worked cases,
// then on every GPU-API backend against the double-precision CPU reference and against what a
// gate must do whatever the numerics: a gate that does not lift holds the column that runs away
// without it, and fluid passes the gate's plane only below its rising lower edge. The GPU keeps
// the gate's clock in velocity.w (integrate.comp); a clock that did not advance would keep the
// gate shut and fail the agreement. Any validation or debug message fails (StrictBackendTest).
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/metrics.hpp"
#include "core/reference_solver.hpp"
#include "tests/support.hpp"

namespace sph::test {
namespace {

SimParams gate_params() {
  SimParams p;
  p.box = {{0.0, 0.0, 0.0}, {5.0, 2.5, 0.0}};
  p.gate_x = 1.0;
  p.gate_speed = 2.0;  // the lower edge at 2 t
  p.wall_damping = 0.5;
  return p;
}

TEST(GateRule, ClampsACrossingFromTheLeftAboveTheRisingEdgeOnly) {
  const SimParams p = gate_params();
  const double t = 0.25;  // edge at y = 0.5
  auto apply = [&](glm::dvec3 x_old, glm::dvec3 x) {
    glm::dvec3 v(3.0, -1.0, 0.0);
    ReferenceSolver::apply_gate(p, t, x_old, x, v);
    return std::make_pair(x, v);
  };
  // Above the edge, coming from the left: held on the plane, x velocity reversed and damped.
  auto [held, v_held] = apply({0.99, 0.6, 0.0}, {1.01, 0.6, 0.0});
  EXPECT_EQ(held, glm::dvec3(1.0, 0.6, 0.0));
  EXPECT_EQ(v_held, glm::dvec3(-1.5, -1.0, 0.0));
  // From the plane itself (held last step) it stays held.
  EXPECT_EQ(apply({1.0, 0.6, 0.0}, {1.02, 0.6, 0.0}).first.x, 1.0);
  // Below the edge the fluid passes; so does anything already right of the plane, and
  // anything that stays left of it.
  EXPECT_EQ(apply({0.99, 0.4, 0.0}, {1.01, 0.4, 0.0}).first.x, 1.01);
  EXPECT_EQ(apply({1.01, 0.6, 0.0}, {1.05, 0.6, 0.0}).first.x, 1.05);
  EXPECT_EQ(apply({0.9, 0.6, 0.0}, {0.95, 0.6, 0.0}).first.x, 0.95);
  // Later the same height is below the edge.
  glm::dvec3 x(1.01, 0.6, 0.0), v(3.0, 0.0, 0.0);
  ReferenceSolver::apply_gate(p, 0.35, {0.99, 0.6, 0.0}, x, v);
  EXPECT_EQ(x.x, 1.01);
  // No gate: nothing happens.
  SimParams none = p;
  none.gate_speed = 0.0;
  x = {1.01, 0.6, 0.0};
  ReferenceSolver::apply_gate(none, t, {0.99, 0.6, 0.0}, x, v);
  EXPECT_EQ(x.x, 1.01);
}

TEST(GateRule, SceneDefaultsAndBadValues) {
  const Scene s = scene("martin_moyce", Preset::physical, 1000, {{"gate_speed", 4.0}});
  EXPECT_TRUE(s.config->has_gate());
  EXPECT_EQ(s.config->gate_x, 1.0);  // the column's right face
  EXPECT_FALSE(scene("martin_moyce", Preset::physical, 1000).config->has_gate());
  EXPECT_EQ(scene("martin_moyce", Preset::physical, 1000, {{"gate_speed", 4.0}, {"gate_x", 2.0}}).config->gate_x, 2.0);
  EXPECT_THROW(scene("martin_moyce", Preset::physical, 1000, {{"gate_speed", -1.0}}), InvalidInput);
  EXPECT_THROW(scene("martin_moyce", Preset::physical, 1000, {{"gate_speed", 4.0}, {"gate_x", 7.0}}), InvalidInput);
}

// How many particles lie right of the gate's plane.
std::size_t past_gate(const SimParams& p, const ParticleState& s) {
  std::size_t n = 0;
  for (const auto& x : s.position) n += x.x > p.gate_x ? 1 : 0;
  return n;
}

class Gate : public StrictBackendTest, public ::testing::WithParamInterface<std::string> {};

// The scene of these tests: Martin & Moyce's column at N = 1000 (dt 3.2e-4 s), grid search.
constexpr std::int64_t kParticles = 1000;
constexpr int kSteps = 600;  // 0.19 s: a gate at 4 m/s has lifted 0.78 m of the 2 m column

TEST_P(Gate, FollowsTheReferenceAndPassesFluidOnlyBelowItsEdge) {
  auto backend = make_backend_or_skip(GetParam());
  if (!backend) return;
  // Both ways integrate.comp reads the clock: from the sorted copy (grid) and in place (brute).
  for (const char* mode : {"grid", "brute"}) {
    SCOPED_TRACE(mode);
    const Scene s = scene("martin_moyce", Preset::physical, kParticles, {{"neighbor", mode}, {"gate_speed", 4.0}});
    const SimParams& p = s.config.params();
    ReferenceSolver ref(s.config, s.initial);
    backend->load(s.config, s.initial);
    ref.step();
    backend->step(1);
    EXPECT_LE(compare_states(s.config, backend->read_state(), ref.state()).max_position_h, 1e-5);
    // In batches of 10 steps: whatever crossed the plane from the left did so below the edge's
    // height at the batch's end (the edge only rises).
    ParticleState before = backend->read_state();
    for (int done = 1; done < kSteps;) {
      const int k = std::min(10, kSteps - done);
      backend->step(k);
      for (int j = 0; j < k; ++j) ref.step();
      done += k;
      const ParticleState now = backend->read_state();
      const double edge = p.box.min.y + p.gate_speed * done * p.dt;
      for (std::size_t i = 0; i < now.size(); ++i)
        if (before.position[i].x <= p.gate_x && now.position[i].x > p.gate_x) {
          ASSERT_LE(std::min(before.position[i].y, now.position[i].y), edge + 1e-6)
              << "particle " << i << " crossed the gate above its edge by step " << done;
        }
      before = now;
    }
    const ParticleState gpu = backend->read_state();
    const StateDeviation d = compare_states(s.config, gpu, ref.state());
    const std::size_t gpu_past = past_gate(p, gpu), ref_past = past_gate(p, ref.state());
    std::printf("[ measured ] %s %s gate 4 m/s, martin_moyce N=%lld, %d steps: max |dx| %.3g h, rms %.3g h; past "
                "the gate %zu (reference %zu)\n",
                GetParam().c_str(), mode, static_cast<long long>(kParticles), kSteps, d.max_position_h, d.rms_position_h,
                gpu_past, ref_past);
    // Float against double through 600 steps of a collapsing column (measured on lavapipe and
    // llvmpipe: rms 3.4e-3 h, max 0.019 h).
    EXPECT_LE(d.rms_position_h, 1e-2);
    EXPECT_LE(d.max_position_h, 5e-2);
    EXPECT_GT(ref_past, 10u) << "the gate's edge rose past the bottom rows: fluid must have passed";
    EXPECT_LE(std::abs(static_cast<double>(gpu_past) - static_cast<double>(ref_past)), 2.0);
  }
}

TEST_P(Gate, AGateThatDoesNotLiftHoldsTheColumn) {
  auto backend = make_backend_or_skip(GetParam());
  if (!backend) return;
  auto run = [&](const Overrides& o) {
    Overrides all = o;
    all["neighbor"] = "grid";
    const Scene s = scene("martin_moyce", Preset::physical, kParticles, all);
    backend->load(s.config, s.initial);
    backend->step(kSteps);
    return std::make_pair(s, backend->read_state());
  };
  // An edge rising 1e-4 m/s is 2e-5 m above the floor at the end, far below the lowest lattice
  // row (dx / 2 = 0.022 m): at most a particle that slid down the plate onto the floor (the
  // clamp's y = 0) passes under it.
  const auto [gated, held] = run({{"gate_speed", 1e-4}});
  const auto [free, released] = run({});
  const double gate_x = gated.config->gate_x;
  const double edge = gated.config->gate_speed * kSteps * gated.config->dt;
  std::size_t beyond_held = 0, beyond_free = 0;
  for (const auto& x : held.position)
    if (x.x > gate_x) {
      ++beyond_held;
      EXPECT_LE(x.y, edge + 0.05 * gated.config->h) << "a particle passed the gate above its edge";
    }
  for (const auto& x : released.position) beyond_free += x.x > gate_x ? 1 : 0;
  EXPECT_LE(beyond_held, 2u) << "particles passed a gate that never opened";
  EXPECT_GT(beyond_free, 50u) << "without the gate the column spreads past x = " << gate_x;
  const Metrics m = compute_metrics(gated.config, held), mf = compute_metrics(free.config, released);
  std::printf("[ measured ] %s %d steps: kinetic energy held %.3g J, released %.3g J; particles past x = %g: %zu "
              "held, %zu without the gate\n",
              GetParam().c_str(), kSteps, m.kinetic_energy, mf.kinetic_energy, gate_x, beyond_held, beyond_free);
  EXPECT_EQ(m.non_finite, 0u);
  // The held column only settles (the start-up transient of a lattice at rest density).
  EXPECT_LT(m.kinetic_energy, 0.25 * mf.kinetic_energy);
}

std::string backend_name(const ::testing::TestParamInfo<std::string>& info) { return info.param; }
INSTANTIATE_TEST_SUITE_P(AllBackends, Gate, ::testing::ValuesIn(all_backends()), backend_name);

}  // namespace
}  // namespace sph::test
