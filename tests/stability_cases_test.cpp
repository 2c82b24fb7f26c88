// Stress cases on every backend (studies/stability.cpp, stress_cases): coincident
// particles (a pair on one lattice site, clusters of 64 at one point) and particles exactly on
// the walls and in the corners (8 coincident in each, moving into the walls), under both presets.
// The kernels' rule for r = 0 is a zero pair pressure force (a particle on a mirror wall is
// pushed off along the wall's normal instead), so every value stays finite and nothing leaves
// the box; the coincident pair, whose forces are equal term by term, stays one point on the
// backends that sum in a fixed order.
#include <cmath>

#include <gtest/gtest.h>

#include "studies/stability.hpp"
#include "tests/support.hpp"

namespace sph {
namespace {

using studies::StressCase;

const StressCase& find_case(const std::string& name) {
  static const std::vector<StressCase> cases = studies::stress_cases();
  for (const auto& c : cases)
    if (c.name == name) return c;
  throw std::runtime_error("no stress case " + name);
}

class StabilityStressCases : public test::StrictBackendTest, public ::testing::WithParamInterface<std::string> {};

TEST_P(StabilityStressCases, CoincidentAndCornerParticlesStayFinite) {
  auto backend = test::make_backend_or_skip(GetParam());
  if (!backend) GTEST_SKIP() << "no " << GetParam() << " device here";
  for (const char* name : {"coincident_pair", "coincident_pair_paper", "coincident_cluster", "coincident_cluster_paper",
                           "walls_and_corners", "walls_and_corners_paper"}) {
    SCOPED_TRACE(name);
    StressCase c = find_case(name);
    c.steps = 100;
    c.check_every = 20;
    const studies::StressResult r = studies::run_stress_case(*backend, GetParam(), c);
    EXPECT_TRUE(r.finite) << "first non-finite state after step " << r.first_non_finite;
    EXPECT_EQ(r.steps, 100);
    EXPECT_NE(r.verdict.reason, BlowUp::non_finite) << r.verdict.message;
    EXPECT_NE(r.verdict.reason, BlowUp::escaped) << r.verdict.message;
    EXPECT_NE(r.verdict.reason, BlowUp::fast_move) << r.verdict.message;
    EXPECT_GT(r.density_min, 0.0);
  }
}

// The pair's two particles see the same neighbours with the same values, and each other at r = 0
// (no pressure term, a zero viscous term), so in a fixed summation order (brute) their forces are
// equal bit for bit and they move as one point; the cluster likewise.
TEST_P(StabilityStressCases, CoincidentParticlesMoveAsOnePointUnderBruteForce) {
  auto backend = test::make_backend_or_skip(GetParam());
  if (!backend) GTEST_SKIP() << "no " << GetParam() << " device here";
  for (const char* name : {"coincident_pair", "coincident_pair_paper"}) {
    SCOPED_TRACE(name);
    const StressCase& c = find_case(name);
    Overrides o = c.overrides;
    o["neighbor"] = "brute";
    const Scene s = build_scene(c.spec, c.preset, c.particles, o);
    // The explicit particle is the last; its lattice twin is the one at the same position.
    const std::size_t extra = s.initial.size() - 1;
    std::size_t twin = extra;
    for (std::size_t i = 0; i < extra; ++i)
      if (s.initial.position[i] == s.initial.position[extra]) twin = i;
    ASSERT_NE(twin, extra) << "the explicit particle is not on a lattice site";
    backend->load(s.config, s.initial);
    backend->step(50);
    const ParticleState after = backend->read_state();
    EXPECT_TRUE(studies::all_finite(after));
    EXPECT_EQ(after.position[twin], after.position[extra]);
    EXPECT_NE(after.position[twin], s.initial.position[twin]) << "the pair did not move at all";
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, StabilityStressCases, ::testing::ValuesIn(test::all_backends()),
                         [](const auto& param_info) { return param_info.param; });

}  // namespace
}  // namespace sph
