// Every GPU-API backend against the independent expectation: the double-precision CPU reference
// (core/reference_solver.hpp) on the same scene, and itself across work-group sizes. Parameterised
// over sph::test::api_backends(), so each backend registered in this binary runs every case; a
// backend without a device here skips. Any validation/debug message fails (StrictBackendTest).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/metrics.hpp"
#include "core/reference_solver.hpp"
#include "tests/support.hpp"

namespace sph::test {
namespace {

class BackendAgreement : public StrictBackendTest, public ::testing::WithParamInterface<std::string> {
 protected:
  std::unique_ptr<Backend> backend_or_skip(const BackendOptions* options = nullptr) {
    if (!backend_available(GetParam())) return nullptr;
    return BackendRegistry::instance().create(GetParam(), options ? *options : strict_options());
  }
};

#define SPH_BACKEND_OR_SKIP(var, ...)                                             \
  auto var = backend_or_skip(__VA_ARGS__);                                        \
  if (!var) GTEST_SKIP() << GetParam() << ": no device on this machine"

// A GPU state against the reference's at the same step.
struct Checkpoint {
  int step = 0;
  StateDeviation deviation;
  double median_position_h = 0.0;  // the bulk, whatever a few particles do
  double kinetic_energy_rel = 0.0;
  double total_energy_rel = 0.0;
};

Checkpoint compare(const SimConfig& config, int step, const ParticleState& gpu, const ParticleState& reference) {
  Checkpoint c;
  c.step = step;
  c.deviation = compare_states(config, gpu, reference);
  std::vector<double> e(gpu.size());
  for (std::size_t i = 0; i < gpu.size(); ++i) e[i] = glm::length(gpu.position[i] - reference.position[i]) / config->h;
  std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2), e.end());
  c.median_position_h = e[e.size() / 2];
  const Metrics g = compute_metrics(config, gpu), r = compute_metrics(config, reference);
  c.kinetic_energy_rel = std::abs(g.kinetic_energy / r.kinetic_energy - 1.0);
  c.total_energy_rel = std::abs(g.total_energy / r.total_energy - 1.0);
  return c;
}

// The reference's states at the checkpoints, computed once per configuration for every backend
// and neighbour mode: the mode and the work-group size only change the GPU side (the reference
// always sums every candidate in double precision).
const std::map<int, ParticleState>& reference_states(const Scene& s, const std::vector<int>& steps) {
  struct Entry {
    SimParams params;
    std::vector<int> steps;
    std::map<int, ParticleState> states;
  };
  static std::vector<Entry> cache;
  SimParams key = s.config.params();
  key.neighbor_mode = NeighborMode::brute;
  key.workgroup_size = 128;
  for (const Entry& e : cache)
    if (e.params == key && e.steps == steps) return e.states;
  Entry e{key, steps, {}};
  ReferenceSolver reference(s.config, s.initial);
  int done = 0;
  for (int target : steps) {
    for (; done < target; ++done) reference.step();
    e.states.emplace(target, reference.state());
  }
  cache.push_back(std::move(e));
  return cache.back().states;
}

// The GPU run of a scene compared with the reference at each checkpoint (ascending steps).
std::vector<Checkpoint> run_against_reference(Backend& backend, const Scene& s, const std::vector<int>& steps) {
  const auto& reference = reference_states(s, steps);
  backend.load(s.config, s.initial);
  std::vector<Checkpoint> out;
  int done = 0;
  for (int target : steps) {
    backend.step(target - done);
    done = target;
    out.push_back(compare(s.config, target, backend.read_state(), reference.at(target)));
    const Checkpoint& c = out.back();
    // Measured numbers in the log: the report quotes them, and a regression shows its size.
    std::printf("[ measured ] %s %s/%s N=%lld %s step %d: max |dx| %.3g h, median %.3g h, rms %.3g h; "
                "kinetic energy %.2g, total energy %.2g relative\n",
                backend.device().api.c_str(), s.name.c_str(), std::string(to_string(s.preset)).c_str(),
                static_cast<long long>(s.config->particles),
                std::string(to_string(backend.active_neighbor_mode())).c_str(), target, c.deviation.max_position_h,
                c.median_position_h, c.deviation.rms_position_h, c.kinetic_energy_rel, c.total_energy_rel);
  }
  return out;
}

constexpr double kOneStepBound = 1e-5;     // max |dx| in h
constexpr double kHundredStepBound = 1e-3;  // max |dx| in h

// Scenes whose every particle follows the reference for 100 steps.
void expect_tracks_reference(Backend& backend, const Scene& s) {
  const auto c = run_against_reference(backend, s, {1, 100});
  EXPECT_LE(c[0].deviation.max_position_h, kOneStepBound) << s.name;
  EXPECT_LE(c[1].deviation.max_position_h, kHundredStepBound) << s.name;
}

// The paper's dam break cannot meet 1e-3 h for every particle after 100 steps, in float or in
// double: its lattice is exactly symmetric, and when the bottom row lands on the floor (step ~43
// at N = 2000) each floor particle is squeezed by its column (p ~ 4e7) between left and right
// neighbours at mirror positions. Its sideways force is a difference of nearly equal terms whose
// sign rounding decides: one run sends it left at 5 units/s, the other keeps it in place. Two
// double-precision reference runs whose initial positions differ by 1e-7 h at random diverge the
// same way (max 2e-5 h at step 40, 0.05 h at 45, 0.77 h at 100). So every particle is held to
// 1e-3 h up to step 40, before the landing, and after 100 steps the bulk is: the median particle
// (measured 3.5e-5 h on lavapipe) and the kinetic and total energy (1e-4, 3e-4).
void expect_tracks_reference_until_the_floor_landing(Backend& backend, const Scene& s) {
  const auto c = run_against_reference(backend, s, {1, 40, 100});
  EXPECT_LE(c[0].deviation.max_position_h, kOneStepBound);
  EXPECT_LE(c[1].deviation.max_position_h, kHundredStepBound);
  EXPECT_LE(c[2].median_position_h, kHundredStepBound);
  EXPECT_LE(c[2].kinetic_energy_rel, 1e-2);
  EXPECT_LE(c[2].total_energy_rel, 1e-2);
}

TEST_P(BackendAgreement, PaperDamBreakMatchesReference) {
  SPH_BACKEND_OR_SKIP(backend);
  expect_tracks_reference_until_the_floor_landing(*backend, scene("dam_break", Preset::paper, 2000));
}

TEST_P(BackendAgreement, PhysicalDamBreak2DMatchesReference) {
  SPH_BACKEND_OR_SKIP(backend);
  expect_tracks_reference(*backend, scene("dam_break", Preset::physical, 1000));
}

TEST_P(BackendAgreement, PhysicalDamBreak3DMatchesReference) {
  SPH_BACKEND_OR_SKIP(backend);
  expect_tracks_reference(*backend, scene("dam_break_3d", Preset::physical, 1000));
}

// The tiled kernels stage neighbours through shared memory but must do the same arithmetic.
TEST_P(BackendAgreement, TiledNeighbourSearchMatchesReference) {
  SPH_BACKEND_OR_SKIP(backend);
  const Overrides tiled = {{"neighbor", "brute_tiled"}};
  expect_tracks_reference_until_the_floor_landing(*backend, scene("dam_break", Preset::paper, 2000, tiled));
  EXPECT_EQ(backend->active_neighbor_mode(), NeighborMode::brute_tiled);
  expect_tracks_reference(*backend, scene("dam_break_3d", Preset::physical, 1000, tiled));
  EXPECT_EQ(backend->active_neighbor_mode(), NeighborMode::brute_tiled);
}

// The work-group size changes how threads are grouped (and the tile size), never the order in
// which a particle sums its neighbours: every size gives the same state to float rounding.
TEST_P(BackendAgreement, EveryWorkgroupSizeGivesTheSameState) {
  SPH_BACKEND_OR_SKIP(backend);
  const DeviceLimits& lim = backend->device().limits;
  const std::uint32_t max_wg = std::min(lim.max_workgroup_size_x, lim.max_workgroup_invocations);
  ASSERT_GE(max_wg, 16u);
  for (const char* mode : {"brute", "brute_tiled"}) {
    ParticleState first;
    for (std::uint32_t wg = 16; wg <= max_wg; wg *= 2) {
      // N = 1000 is a multiple of none of these sizes above 8: every size has idle threads.
      const Scene s = scene("dam_break", Preset::paper, 1000, {{"neighbor", mode}, {"workgroup_size", wg}});
      backend->load(s.config, s.initial);
      backend->step(20);
      const ParticleState state = backend->read_state();
      if (wg == 16) {
        first = state;
        continue;
      }
      const StateDeviation d = compare_states(s.config, state, first);
      std::printf("[ measured ] %s %s wg %u vs wg 16 after 20 steps: max |dx| %.3g h, max density %.3g rho0\n",
                  GetParam().c_str(), mode, wg, d.max_position_h, d.max_density_rel);
      EXPECT_LE(d.max_position_h, 1e-6) << mode << " wg " << wg;
      EXPECT_LE(d.max_density_rel, 1e-5) << mode << " wg " << wg;
    }
  }
}

// N = 1999 is not a multiple of the work-group size: the trailing threads of the last group must
// neither read nor write past N (the paper's code lacked this guard). Canaries after every buffer,
// bound with it, must be untouched after 100 steps.
TEST_P(BackendAgreement, GuardRegionsUntouchedWhenNIsNotAMultipleOfTheWorkgroupSize) {
  SPH_BACKEND_OR_SKIP(backend);
  plant_guards(*backend, 256);
  for (const auto& [mode, wg] : {std::pair<const char*, int>{"brute", 128}, {"brute_tiled", 256}}) {
    const Scene s = scene("dam_break", Preset::paper, 1999, {{"neighbor", mode}, {"workgroup_size", wg}});
    backend->load(s.config, s.initial);
    EXPECT_EQ(corrupted_guard_bytes(*backend), 0u) << mode << ": canaries wrong right after load";
    backend->step(100);
    EXPECT_EQ(corrupted_guard_bytes(*backend), 0u) << mode << " wg " << wg;
    const Metrics m = compute_metrics(s.config, backend->read_state());
    EXPECT_EQ(m.non_finite, 0) << mode;
  }
}

std::string backend_name(const ::testing::TestParamInfo<std::string>& info) { return info.param; }

INSTANTIATE_TEST_SUITE_P(ApiBackends, BackendAgreement, ::testing::ValuesIn(api_backends()), backend_name);

}  // namespace
}  // namespace sph::test
