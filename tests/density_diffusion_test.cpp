// The continuity density and delta-SPH density diffusion (SimParams::density_model, delta):
//   - the renormalised density gradient is exact for a linear field; the diffusive term leaves a
//     linear field alone, moves density without creating any (sum V_i D_i = 0) and flattens a bump;
//   - with the symmetric pressure force the continuity density conserves energy pair by pair,
//     mirror images included (the pressure power is minus the internal energy's rate), which the
//     summation density does not;
//   - scenes start at rest or hydrostatic density; bad inputs are refused;
//   - every GPU-API backend in every neighbour mode follows the CPU reference, and the flag
//     shows in the result;
//   - off (the default), the GPU program is the summation program: the same kernels and passes,
//     no gradient buffer, the new constants 0 (the specialised SPIR-V being the same as before
//     the option existed is checked by scripts/check_spec_off.sh).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <random>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/metrics.hpp"
#include "core/presets.hpp"
#include "core/reference_solver.hpp"
#include "kernels/kernels.hpp"
#include "tests/support.hpp"

namespace sph::test {
namespace {

// A lattice in open space (clamped walls far away): spacing h / 2, density a linear field.
struct Lattice {
  SimParams p;
  ParticleState s;
};
Lattice linear_lattice(int dimension, const glm::dvec3& slope) {
  Lattice l;
  SimParams& p = l.p;
  p.dimension = dimension;
  p.h = 0.1;
  p.rest_density = 1000.0;
  p.mass = p.rest_density * std::pow(p.h / 2, dimension);
  p.stiffness = 1e4;
  p.dt = 1e-4;
  p.box = Box{{-2, -2, -2}, {2, 2, 2}};
  if (dimension == 2) p.box.min.z = p.box.max.z = 0.0;
  p.wall_model = WallModel::clamp_all;
  p.kernels = KernelNormalization::dimension;
  p.pressure_form = PressureForm::symmetric;
  p.pressure_kernel = PressureKernel::wendland;
  p.density_model = DensityModel::continuity;
  p.delta = 0.1;
  const int side = dimension == 2 ? 12 : 7;
  const int zn = dimension == 3 ? side : 1;
  for (int z = 0; z < zn; ++z)
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x) {
        const glm::dvec3 q(x * p.h / 2, y * p.h / 2, dimension == 3 ? z * p.h / 2 : 0.0);
        l.s.position.push_back(q);
        l.s.density.push_back(p.rest_density * (1.0 + glm::dot(slope, q)));
      }
  l.s.dimension = dimension;
  l.s.velocity.assign(l.s.position.size(), glm::dvec3(0.0));
  l.s.pressure.assign(l.s.position.size(), 0.0);
  p.particles = static_cast<std::int64_t>(l.s.size());
  return l;
}

TEST(DeltaSph, RenormalisedGradientIsExactForALinearField) {
  for (int d : {2, 3}) {
    const glm::dvec3 slope = d == 2 ? glm::dvec3(0.03, -0.05, 0.0) : glm::dvec3(0.03, -0.05, 0.02);
    Lattice l = linear_lattice(d, slope);
    ReferenceSolver ref(SimConfig(l.p), l.s);
    const auto grad = ref.density_gradients();
    double worst = 0.0;
    for (const auto& g : grad) worst = std::max(worst, glm::length(g / l.p.rest_density - slope) / glm::length(slope));
    std::printf("[ measured ] %dD lattice of %zu, corners and faces included: worst |grad rho - exact| %.2g of |grad rho|\n",
                d, grad.size(), worst);
    EXPECT_LT(worst, 1e-9) << d << "D";  // every particle, the lattice's edges and corners too
  }
}

TEST(DeltaSph, DiffusionLeavesALinearFieldAloneAndConservesAndSmoothsABump) {
  for (int d : {2, 3}) {
    const glm::dvec3 slope = d == 2 ? glm::dvec3(0.03, -0.05, 0.0) : glm::dvec3(0.03, -0.05, 0.02);
    Lattice l = linear_lattice(d, slope);
    {
      ReferenceSolver ref(SimConfig(l.p), l.s);
      const auto rates = ref.density_rates();
      double worst = 0.0;
      for (const double r : rates.diffusion) worst = std::max(worst, std::abs(r));
      // Against the rate the same field would get without the gradient correction.
      EXPECT_LT(worst, 1e-9 * l.p.rest_density / l.p.dt) << d << "D: a linear field is diffused";
    }
    // A bump on a uniform field: the bump loses density, the total sum V_i D_i stays 0 (the term
    // is antisymmetric in each pair), and the field's variance falls: sum V_i (rho_i - rho0) D_i < 0.
    // (Not every neighbour gains: the gradient correction takes from those at the kernel's edge.)
    Lattice u = linear_lattice(d, glm::dvec3(0.0));
    const std::size_t centre = u.s.size() / 2 + (d == 2 ? 6 : 0);
    u.s.density[centre] *= 1.01;
    ReferenceSolver ref(SimConfig(u.p), u.s);
    const auto rates = ref.density_rates();
    double total = 0.0, magnitude = 0.0, variance_rate = 0.0;
    for (std::size_t i = 0; i < rates.diffusion.size(); ++i) {
      const double v = u.p.mass / u.s.density[i];
      total += v * rates.diffusion[i];
      magnitude += std::abs(v * rates.diffusion[i]);
      variance_rate += v * (u.s.density[i] - u.p.rest_density) * rates.diffusion[i];
    }
    EXPECT_LT(rates.diffusion[centre], 0.0);
    EXPECT_LT(variance_rate, 0.0);
    EXPECT_LT(std::abs(total), 1e-12 * magnitude) << d << "D";
    for (const double c : rates.continuity) EXPECT_EQ(c, 0.0);  // nothing moves
  }
}

// A moving, compressed state (the physical dam break after 300 steps: the column has landed on
// the floor even with clamped walls, whose lattice starts on the walls and falls first).
// Warmed up once per configuration for every test and backend (grid neighbours).
Scene moving_scene(int dimension, const Overrides& extra) {
  Overrides o = {{"delta", 0.1}, {"neighbor", "grid"}};
  for (const auto& [k, v] : extra) o[k] = v;
  static std::deque<std::pair<std::pair<int, Overrides>, Scene>> cache;
  for (const auto& [key, cached] : cache)
    if (key.first == dimension && key.second == o) return cached;
  Scene s = dimension == 2 ? scene("martin_moyce", Preset::physical, 400, o) : scene("dam_break_3d", Preset::physical, 500, o);
  ReferenceSolver warm(s.config, s.initial);
  for (int k = 0; k < 300; ++k) warm.step();
  s.initial = warm.state();
  for (std::size_t i = 0; i < s.initial.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      s.initial.position[i][a] = float_rounded(s.initial.position[i][a]);
      s.initial.velocity[i][a] = float_rounded(s.initial.velocity[i][a]);
    }
    s.initial.density[i] = float_rounded(s.initial.density[i]);
  }
  cache.push_back({{dimension, o}, s});
  return s;
}

// The continuity equation with the symmetric force and the same gradient kernel: the pressure
// forces' power is exactly minus the internal energy's rate, mirror images and their kinematic
// velocity included. The summation density (poly6 sum, Wendland force) has no such balance.
TEST(ContinuityDensity, PressureWorkIsMinusTheInternalEnergyRate) {
  for (int d : {2, 3}) {
    const Scene s = moving_scene(d, {{"delta", 0.0}, {"density", "continuity"}});
    ReferenceSolver ref(s.config, s.initial);
    const auto e = ref.energy_rates();
    std::printf("[ measured ] %dD continuity: pressure power %.6g W, internal energy rate %.6g W, imbalance %.2g\n", d,
                e.pressure, e.internal, e.pressure + e.internal);
    ASSERT_GT(std::abs(e.pressure), 0.0);
    EXPECT_LT(std::abs(e.pressure + e.internal), 1e-9 * std::abs(e.pressure)) << d << "D";
    EXPECT_EQ(e.diffusion, 0.0);
    Scene summed = s;
    SimParams p = s.config.params();
    p.density_model = DensityModel::summation;
    p.delta = 0.0;
    summed.config = SimConfig(p);
    ReferenceSolver sum(summed.config, summed.initial);
    const auto es = sum.energy_rates();
    std::printf("[ measured ] %dD summation on the same state: pressure power %.6g W, internal energy rate %.6g W\n", d,
                es.pressure, es.internal);
    EXPECT_GT(std::abs(es.pressure + es.internal), 1e-3 * std::abs(es.pressure)) << d << "D";
  }
}

TEST(ContinuityDensity, ScenesStartAtRestOrHydrostaticDensity) {
  const Scene rest = scene("martin_moyce", Preset::physical, 400, {{"delta", 0.1}});
  EXPECT_TRUE(rest.config->continuity());
  for (const double rho : rest.initial.density) EXPECT_EQ(rho, rest.config->rest_density);
  const Scene summed = scene("martin_moyce", Preset::physical, 400);
  EXPECT_FALSE(summed.config->continuity());
  EXPECT_EQ(summed.config->delta, 0.0);
  for (const double rho : summed.initial.density) EXPECT_EQ(rho, 0.0);  // as before: summed at the first step
  // hydrostatic_start: p = k (rho - rho0) is the weight of the fluid above each particle in the
  // incompressible lattice it came from (rho0 g (H - m)), so the bottom row carries about rho0 g H.
  const Scene h = scene("hydrostatic", Preset::physical, 800, {{"density", "continuity"}, {"hydrostatic_start", true}});
  const SimParams& p = h.config.params();
  double bottom = 0.0;
  int count = 0;
  for (std::size_t i = 0; i < h.initial.size(); ++i)
    if (h.initial.position[i].y < p.box.min.y + h.spacing) bottom += p.stiffness * (h.initial.density[i] / p.rest_density - 1.0), ++count;
  bottom /= count;
  const double H = 1.0;  // the block's height (the lattice's top surface is H, dx / 2 above the top row)
  EXPECT_NEAR(bottom, 9.81 * (H - h.spacing / 2), 1e-3 * 9.81);
}

TEST(ContinuityDensity, BadInputIsRefused) {
  EXPECT_THROW(scene("martin_moyce", Preset::physical, 400, {{"delta", -0.1}}), InvalidInput);
  EXPECT_THROW(scene("martin_moyce", Preset::physical, 400, {{"delta", 0.1}, {"density", "summation"}}), InvalidInput);
  EXPECT_THROW(scene("martin_moyce", Preset::physical, 400, {{"density", "integrated"}}), InvalidInput);
  EXPECT_THROW(scene("martin_moyce", Preset::physical, 400, {{"delta", "big"}}), InvalidInput);
  Scene s = scene("martin_moyce", Preset::physical, 400, {{"delta", 0.1}});
  s.initial.density[7] = 0.0;
  EXPECT_THROW(ReferenceSolver(s.config, s.initial), InvalidInput);
  DeviceInfo device;
  device.software = true;
  const kernels::Program program(s.config, device);
  EXPECT_THROW(program.upload_contents(s.initial), InvalidInput);
}

std::vector<kernels::Kernel> kernels_of(const Scene& s) {
  DeviceInfo device;
  device.software = true;
  return kernels::Program(s.config, device).kernels();
}

std::uint32_t spec_value(const kernels::Pass& pass, std::uint32_t id) {
  for (const auto& c : pass.spec)
    if (c.id == id) return c.value;
  ADD_FAILURE() << "no spec constant " << id;
  return 0;
}

// Off, the program is the summation program (density_pressure, never the new kernels, the
// gradient buffer one word, both new constants 0); continuity swaps density_pressure for
// density_continuity; delta adds density_gradient and its buffer.
TEST(ContinuityDensity, OffIsTheSummationProgram) {
  using kernels::Kernel;
  DeviceInfo device;
  device.software = true;
  for (const char* mode : {"brute", "brute_tiled", "grid"}) {
    const Scene off = scene("martin_moyce", Preset::physical, 600, {{"neighbor", mode}});
    const Scene on = scene("martin_moyce", Preset::physical, 600, {{"neighbor", mode}, {"delta", 0.1}});
    const Scene plain = scene("martin_moyce", Preset::physical, 600, {{"neighbor", mode}, {"density", "continuity"}});
    const kernels::Program program(off.config, device);
    auto k = program.kernels();
    EXPECT_NE(std::find(k.begin(), k.end(), Kernel::density_pressure), k.end()) << mode;
    EXPECT_EQ(std::find(k.begin(), k.end(), Kernel::density_continuity), k.end()) << mode;
    EXPECT_EQ(std::find(k.begin(), k.end(), Kernel::density_gradient), k.end()) << mode;
    for (const auto& pass : program.step_passes())
      if (pass.kind == kernels::PassKind::dispatch) {
        EXPECT_EQ(spec_value(pass, kernels::kSpecContinuity), 0u);
        EXPECT_EQ(spec_value(pass, kernels::kSpecDeltaSph), 0u);
      }
    for (const auto& b : program.buffers())
      if (b.binding == kernels::kBindDensityGradient) {
        EXPECT_EQ(b.bytes, 4u) << mode;
      }
    k = kernels_of(on);
    EXPECT_EQ(std::find(k.begin(), k.end(), Kernel::density_pressure), k.end()) << mode;
    EXPECT_NE(std::find(k.begin(), k.end(), Kernel::density_gradient), k.end()) << mode;
    EXPECT_NE(std::find(k.begin(), k.end(), Kernel::density_continuity), k.end()) << mode;
    k = kernels_of(plain);
    EXPECT_EQ(std::find(k.begin(), k.end(), Kernel::density_gradient), k.end()) << mode;
    EXPECT_NE(std::find(k.begin(), k.end(), Kernel::density_continuity), k.end()) << mode;
  }
}

struct Deviation {
  double position_h = 0.0, density = 0.0;
};
Deviation deviation(const SimParams& p, const ParticleState& a, const ParticleState& b) {
  Deviation d;
  for (std::size_t i = 0; i < a.size(); ++i) {
    d.position_h = std::max(d.position_h, glm::length(a.position[i] - b.position[i]) / p.h);
    d.density = std::max(d.density, std::abs(a.density[i] - b.density[i]) / p.rest_density);
  }
  return d;
}

constexpr int kSteps = 5;
constexpr double kPositionTolerance = 1e-5;  // h
constexpr double kDensityTolerance = 2e-6;   // of rho0 (float rounding of rho ~ 6e-8 a step)

class DeltaSphApi : public StrictBackendTest, public ::testing::WithParamInterface<std::tuple<std::string, int>> {};

TEST_P(DeltaSphApi, EveryModeFollowsTheReferenceAndTheFlagShows) {
  auto backend = make_backend_or_skip(std::get<0>(GetParam()));
  if (!backend) GTEST_SKIP() << "no " << std::get<0>(GetParam()) << " device here";
  const int d = std::get<1>(GetParam());
  double worst_x = 0.0, worst_rho = 0.0, weakest_flag = 1e300;
  for (const char* walls : {"mirror_no_slip", "clamp_all"}) {
    const Scene base = moving_scene(d, {{"wall_model", walls}});
    for (const double delta : {0.0, 0.1}) {
      SimParams p = base.config.params();
      p.delta = delta;
      p.neighbor_mode = NeighborMode::brute;
      ReferenceSolver ref(SimConfig(p), base.initial);
      for (int k = 0; k < kSteps; ++k) ref.step();
      // The other setting of the flag, and the summation density, from the same state.
      SimParams q = p;
      q.delta = delta > 0.0 ? 0.0 : 0.1;
      ReferenceSolver flipped(SimConfig(q), base.initial);
      SimParams r = p;
      r.delta = 0.0;
      r.density_model = DensityModel::summation;
      ReferenceSolver summed(SimConfig(r), base.initial);
      for (int k = 0; k < kSteps; ++k) flipped.step(), summed.step();
      const double flag_gap = deviation(p, flipped.state(), ref.state()).density;
      const double model_gap = deviation(p, summed.state(), ref.state()).density;
      weakest_flag = std::min({weakest_flag, flag_gap, model_gap});
      EXPECT_GT(flag_gap, 30 * kDensityTolerance) << walls << " delta " << delta;
      EXPECT_GT(model_gap, 30 * kDensityTolerance) << walls << " delta " << delta;
      // The grid also with its pruned search (grid_cell 2 and 3): both density passes loop with it.
      struct Mode {
        NeighborMode mode;
        std::uint32_t grid_cell;
      };
      for (const Mode mode : {Mode{NeighborMode::brute, 1}, Mode{NeighborMode::brute_tiled, 1}, Mode{NeighborMode::grid, 1},
                              Mode{NeighborMode::grid, 2}, Mode{NeighborMode::grid, 3}}) {
        SimParams m = p;
        m.neighbor_mode = mode.mode;
        m.grid_cell = mode.grid_cell;
        m.grid_prune = mode.grid_cell > 1;
        backend->load(SimConfig(m), base.initial);
        backend->step(kSteps);
        const Deviation dev = deviation(p, backend->read_state(), ref.state());
        worst_x = std::max(worst_x, dev.position_h);
        worst_rho = std::max(worst_rho, dev.density);
        EXPECT_LE(dev.position_h, kPositionTolerance)
            << walls << " delta " << delta << " " << to_string(mode.mode) << " grid_cell " << mode.grid_cell;
        EXPECT_LE(dev.density, kDensityTolerance)
            << walls << " delta " << delta << " " << to_string(mode.mode) << " grid_cell " << mode.grid_cell;
      }
    }
  }
  std::printf("[ measured ] %s %dD continuity density, delta 0 / 0.1, mirror / clamped walls, 3 modes and the pruned grid, %d steps: worst "
              "|dx| %.3g h, |drho| %.3g rho0; the smallest flag or model flip changes rho by %.3g rho0\n",
              std::get<0>(GetParam()).c_str(), d, kSteps, worst_x, worst_rho, weakest_flag);
}

INSTANTIATE_TEST_SUITE_P(ApiBackends, DeltaSphApi, ::testing::Combine(::testing::ValuesIn(api_backends()), ::testing::Values(2, 3)),
                         [](const auto& param_info) {
                           return std::get<0>(param_info.param) + "_" + std::to_string(std::get<1>(param_info.param)) + "D";
                         });

}  // namespace
}  // namespace sph::test
