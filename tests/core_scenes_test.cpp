// Scenes and presets: the particle counts of the paper's Table I come out exact, the layouts at
// N = 20000 are the paper's, the scaling rule (spacing, h, mass, dt) holds at every count and
// keeps every count stable, and the physical preset's derived values follow validation.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <utility>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/metrics.hpp"
#include "core/reference_solver.hpp"
#include "tests/support.hpp"

namespace sph {
namespace {

const std::int64_t kTableI[] = {5000, 10000, 20000, 30000, 40000, 50000, 60000};

double f32(double v) { return static_cast<double>(static_cast<float>(v)); }

// The lattice indices of every particle relative to an origin, checking that each sits on the
// lattice of spacing dx (to float rounding) and that no two share a site.
std::set<std::pair<long, long>> lattice_sites(const ParticleState& s, double x0, double y0, double sx, double sy,
                                              double dx) {
  std::set<std::pair<long, long>> sites;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const double fi = (s.position[k].x - x0) / (sx * dx), fj = (s.position[k].y - y0) / (sy * dx);
    const long i = std::lround(fi), j = std::lround(fj);
    EXPECT_NEAR(fi, static_cast<double>(i), 1e-4) << "particle " << k << " is off the lattice in x";
    EXPECT_NEAR(fj, static_cast<double>(j), 1e-4) << "particle " << k << " is off the lattice in y";
    EXPECT_TRUE(sites.insert({i, j}).second) << "particle " << k << " shares a lattice site";
  }
  return sites;
}

TEST(CorePaperScenes, TableICountsAreExactOnTheLatticeOfEachBlock) {
  for (const char* name : {"dam_break", "cube_drop"}) {
    for (std::int64_t n : kTableI) {
      SCOPED_TRACE(testing::Message() << name << " N = " << n);
      const Scene s = test::scene(name, Preset::paper, n);
      ASSERT_EQ(static_cast<std::int64_t>(s.initial.size()), n);
      EXPECT_EQ(s.config->particles, n);
      const bool dam = std::string(name) == "dam_break";
      // dam_break fills [-1, 0) x [-1, 1) from its low corner; cube_drop [-0.625, 0.625) x
      // (-0.6, 1] from its top-left corner, top row on the top wall.
      const auto sites = dam ? lattice_sites(s.initial, -1.0, -1.0, 1.0, 1.0, s.spacing)
                             : lattice_sites(s.initial, -0.625, 1.0, 1.0, -1.0, s.spacing);
      for (const auto& [i, j] : sites) {
        EXPECT_GE(i, 0);
        EXPECT_GE(j, 0);
        EXPECT_LT(static_cast<double>(i) * s.spacing, dam ? 1.0 : 1.25);
        EXPECT_LT(static_cast<double>(j) * s.spacing, dam ? 2.0 : 1.6);
      }
    }
  }
}

TEST(CorePaperScenes, LayoutsAtTwentyThousandAreThePapers) {
  {
    const Scene d = test::scene("dam_break", Preset::paper, 20000);
    EXPECT_NEAR(d.spacing, 0.01, 1e-15);
    const auto sites = lattice_sites(d.initial, -1.0, -1.0, 1.0, 1.0, 0.01);
    ASSERT_EQ(sites.size(), 20000u);
    EXPECT_EQ(*sites.begin(), std::make_pair(0L, 0L));      // the corner (-1, -1)
    EXPECT_EQ(*sites.rbegin(), std::make_pair(99L, 199L));  // 100 columns x 200 rows
  }
  {
    const Scene c = test::scene("cube_drop", Preset::paper, 20000);
    EXPECT_NEAR(c.spacing, 0.01, 1e-15);
    const auto sites = lattice_sites(c.initial, -0.625, 1.0, 1.0, -1.0, 0.01);
    ASSERT_EQ(sites.size(), 20000u);
    EXPECT_EQ(*sites.begin(), std::make_pair(0L, 0L));       // (-0.625, 1): the top-left particle
    EXPECT_EQ(*sites.rbegin(), std::make_pair(124L, 159L));  // 125 columns x 160 rows
    double top = -1.0, bottom = 1.0, left = 1.0;
    for (const auto& x : c.initial.position) {
      top = std::max(top, x.y);
      bottom = std::min(bottom, x.y);
      left = std::min(left, x.x);
    }
    EXPECT_EQ(top, 1.0);
    EXPECT_EQ(left, -0.625);
    EXPECT_NEAR(bottom - (-1.0), 0.41, 1e-6);  // its bottom edge 0.41 above the floor
  }
}

// Every backend starts from the same numbers: each initial coordinate and velocity, and each
// parameter the kernels use, is a float (the GPU backends upload floats; the CPU reference runs
// in double from the same values).
TEST(CoreScenes, InitialStateAndParametersAreFloats) {
  for (const auto& spec : builtin_scenes()) {
    for (const Preset preset : {Preset::paper, Preset::physical}) {
      if (preset == Preset::paper && spec.dimension == 3) continue;
      SCOPED_TRACE(testing::Message() << spec.name << " " << to_string(preset));
      const Scene s = test::scene(spec.name, preset, spec.dimension == 3 ? 3000 : 5000);
      std::int64_t not_float = 0;
      for (std::size_t i = 0; i < s.initial.size(); ++i)
        for (int a = 0; a < 3; ++a)
          not_float += (s.initial.position[i][a] != f32(s.initial.position[i][a])) +
                       (s.initial.velocity[i][a] != f32(s.initial.velocity[i][a]));
      EXPECT_EQ(not_float, 0);
      const SimParams& p = s.config.params();
      for (const double v : {p.h, p.mass, p.rest_density, p.stiffness, p.viscosity, p.dt, p.wall_damping,
                             p.gravity.x, p.gravity.y, p.gravity.z})
        EXPECT_EQ(v, f32(v));
    }
  }
}

// h = 2 dx; m = 0.02 (dx / 0.01)^3 (the paper's 3D-normalised kernels make a 2D lattice's density
// go as m / dx^3, so the density ratio stays the paper's); dt = 1e-4 at the paper's spacing and
// coarser, 1e-4 (dx / 0.01)^2 on finer lattices (the viscous limit, see core/presets.cpp).
TEST(CorePaperScenes, ScalingRuleAtEveryTableICount) {
  for (const char* name : {"dam_break", "cube_drop"}) {
    for (std::int64_t n : kTableI) {
      SCOPED_TRACE(testing::Message() << name << " N = " << n);
      const Scene s = test::scene(name, Preset::paper, n);
      const SimParams& p = s.config.params();
      const double dx = s.spacing, ratio = dx / 0.01;
      // Both blocks cover 2 square units: dx is sqrt(2 / N), or a little less where the
      // lattice must shrink for its last row to hold the remaining particles.
      EXPECT_LE(dx, std::sqrt(2.0 / static_cast<double>(n)) * (1 + 1e-12));
      EXPECT_GT(dx, 0.98 * std::sqrt(2.0 / static_cast<double>(n)));
      EXPECT_EQ(p.h, f32(2.0 * dx));
      EXPECT_EQ(p.mass, f32(0.02 * ratio * ratio * ratio));
      EXPECT_EQ(p.dt, f32(n <= 20000 ? 1e-4 : 1e-4 * ratio * ratio));
      EXPECT_EQ(p.rest_density, 1000.0);
      EXPECT_EQ(p.stiffness, 2000.0);
      EXPECT_EQ(p.viscosity, 3000.0);
      EXPECT_EQ(p.wall_model, WallModel::paper_one_wall);
      EXPECT_EQ(p.wall_damping, f32(0.3));
      EXPECT_TRUE(p.clamp_pressure);
      EXPECT_EQ(p.kernels, KernelNormalization::mueller_3d);
    }
  }
}

// Every count of Table I runs stably under the paper preset: 150 steps (15 ms: the cube lands at
// about 9 ms, the dam-break surge is halfway across the box) up to N = 20000, 100 steps above
// (the numerical instability that the dt rule prevents shows within 50 steps, see the next
// test), the blow-up detector checking every 20 steps. The grid gives the same neighbours as
// brute force (tests/core_solver_test.cpp) and is much faster.
//
// At the paper's own N = 20000 and dt = 1e-4, falling particles approach free-fall speed over
// the box, sqrt(2 g 2) = 198 m/s, i.e. 0.99 h per step; the largest move reaches 0.86 h per step
// at step 200, 0.96 at 225 and 0.98 at 250, past 0.9 h. That is the paper's time step at its own
// resolution (energy keeps decaying, nothing blows up): the detector reports it as a warning
// because the speed stays within the energy bound (tests/stability_detector_test.cpp runs it).
struct StabilityCase {
  const char* scene;
  std::int64_t n;
};

class CorePaperStability : public ::testing::TestWithParam<StabilityCase> {};

struct RunResult {
  StabilityVerdict verdict;
  double max_move_h = 0.0;
  int steps = 0;
};

RunResult run_paper(const char* scene, std::int64_t n, int steps, const Overrides& extra = {}) {
  Overrides o = extra;
  o["neighbor"] = "grid";
  const Scene s = test::scene(scene, Preset::paper, n, o);
  ReferenceSolver solver(s.config, s.initial);
  BlowUpDetector detector(s.config);
  detector.check(0, s.initial);
  RunResult r;
  for (int k = 1; k <= steps; ++k) {
    solver.step();
    r.steps = k;
    if (k % 20 == 0 || k == steps) {
      const Metrics m = compute_metrics(s.config, solver.state());
      r.max_move_h = std::max(r.max_move_h, m.max_step_move_h);
      if (!detector.check(k, solver.state(), &m)) break;
    }
  }
  r.verdict = detector.verdict();
  return r;
}

TEST_P(CorePaperStability, StableWithTheBlowUpDetector) {
  const auto [scene, n] = GetParam();
  const int steps = n <= 20000 ? 150 : 100;
  const RunResult r = run_paper(scene, n, steps);
  std::printf("[ measured ] paper %s N=%lld: %s after %d steps, largest sampled move %.3f h/step\n", scene,
              static_cast<long long>(n), r.verdict.stable ? "stable" : r.verdict.message.c_str(), r.steps,
              r.max_move_h);
  EXPECT_TRUE(r.verdict.stable) << r.verdict.message;
}

INSTANTIATE_TEST_SUITE_P(TableI, CorePaperStability,
                         ::testing::ValuesIn([] {
                           std::vector<StabilityCase> cases;
                           for (const char* s : {"dam_break", "cube_drop"})
                             for (std::int64_t n : kTableI) cases.push_back({s, n});
                           return cases;
                         }()),
                         [](const auto& param_info) {
                           return std::string(param_info.param.scene) + "_" + std::to_string(param_info.param.n);
                         });

// Why dt shrinks with dx^2: the paper's dt = 1e-4 kept at N = 60000 (dx 0.0058, about three
// times the paper's viscous rate times dt) blows up: by step 20 a particle runs at more than
// twice the speed the scene's energy allows (455 m/s at step 10, 3.95 h per step). At N = 40000
// the same dt moves particles 1.05-1.5 h per step but at most 208 m/s, barely above free fall
// over the box (198 m/s), and the energy keeps falling over 300 steps: under-resolved but
// bounded, which the detector reports as a warning, not a blow-up (core/metrics.hpp).
TEST(CorePaperScenes, PapersFixedTimeStepIsUnstableOnFinerLattices) {
  const RunResult r = run_paper("dam_break", 60000, 100, {{"dt", 1e-4}});
  std::printf("[ measured ] paper dam_break N=60000 with dt 1e-4: %s\n",
              r.verdict.stable ? "stable" : r.verdict.message.c_str());
  EXPECT_FALSE(r.verdict.stable);
  // Which check fires first depends on how the compiler rounds the diverging state (release
  // builds see a particle over the energy's speed bound, the sanitizer build's -O2 another of
  // the detector's signs first): any real blow-up reason counts, and a warning does not.
  EXPECT_NE(r.verdict.reason, BlowUp::none) << r.verdict.message;
}

// ---- physical preset ---------------------------------------------------------------------

// The SPH density of the particle nearest the middle of the first block (full kernel support),
// over rho0: the physical preset's mass puts the lattice at rest density.
double middle_density_ratio(const Scene& s) {
  ReferenceSolver ref(s.config, s.initial);
  ref.density_pressure();
  glm::dvec3 lo(1e300), hi(-1e300);
  for (const auto& x : s.initial.position) lo = glm::min(lo, x), hi = glm::max(hi, x);
  const glm::dvec3 mid = 0.5 * (lo + hi);
  std::size_t best = 0;
  for (std::size_t i = 0; i < s.initial.size(); ++i)
    if (glm::length(s.initial.position[i] - mid) < glm::length(s.initial.position[best] - mid)) best = i;
  return ref.state().density[best] / s.config->rest_density;
}

// validation.md: c_s = 10 v_max with v_max = sqrt(2 g H) (H: the highest particle above the
// floor), k = c_s^2, m = rho0 dx^dim, mu = rho0 alpha h c_s / (2 (dim + 2)) (alpha = 0.05),
// dt = min(0.25 h / (c_s + v_max), 0.25 sqrt(h / g), 0.125 h^2 / nu). Worked out here.
TEST(CorePhysicalPreset, DerivedValuesFollowValidationRules) {
  struct Case {
    const char* scene;
    std::int64_t n;
    double dx, top;  // expected spacing and highest particle
  };
  // Under the physical preset's mirror walls a block face on a wall starts half a spacing inside
  // (build_scene): the dam break's top row is at 1 - dx/2, not the paper's 1 - dx.
  for (const Case c : {Case{"dam_break", 20000, 0.01, 0.995}, Case{"hydrostatic", 800, 0.05, -0.025}}) {
    SCOPED_TRACE(c.scene);
    const Scene s = test::scene(c.scene, Preset::physical, c.n);
    const SimParams& p = s.config.params();
    ASSERT_NEAR(s.spacing, c.dx, 1e-12);
    const double H = c.top + 1.0, g = 9.81;
    EXPECT_NEAR(s.fluid_height, H, 1e-6);
    const double v = std::sqrt(2.0 * g * H), cs = 10.0 * v, h = 2.0 * c.dx;
    const double mu = 1000.0 * 0.05 * h * cs / (2.0 * (2 + 2));
    const double dt = std::min({0.25 * h / (cs + v), 0.25 * std::sqrt(h / g), 0.125 * h * h / (mu / 1000.0)});
    EXPECT_NEAR(p.h, h, 1e-7 * h);
    EXPECT_NEAR(p.stiffness, cs * cs, 1e-6 * cs * cs);
    // rho0 dx^2 over the lattice's kernel sum, which for poly6 at h = 2 dx in 2D is 1.01461
    // (summed by hand over the 9 lattice points within h); the lattice's density is then rho0.
    EXPECT_NEAR(p.mass, 1000.0 * c.dx * c.dx / 1.0146128, 1e-6 * p.mass);
    EXPECT_NEAR(middle_density_ratio(s), 1.0, 1e-6);
    EXPECT_NEAR(p.viscosity, mu, 1e-6 * mu);
    EXPECT_NEAR(p.dt, dt, 1e-6 * dt);
    EXPECT_NEAR(p.dt, 0.25 * h / (cs + v), 1e-6 * dt);  // the acoustic limit binds here
    EXPECT_NEAR(p.gravity.y, -g, 1e-6);
    EXPECT_EQ(p.wall_model, WallModel::mirror_no_slip);
    EXPECT_EQ(p.kernels, KernelNormalization::dimension);
    EXPECT_EQ(p.pressure_form, PressureForm::symmetric);
    EXPECT_EQ(p.pressure_kernel, PressureKernel::wendland);
  }
}

// hydrostatic_start: the lattice compressed so that p = k (rho - rho0) carries the column's
// weight. Expectation from the analytic column: interior pressure falls with height at rho0 g
// (the uniform lattice: about 0, as its density is the same at every depth); and the column
// starts at rest, so it moves far less in its first steps than the uniform lattice, which falls
// and rings.
TEST(CorePhysicalPreset, HydrostaticStartCarriesTheWeightFromStepOne) {
  auto measure = [](bool hydrostatic) {
    const Scene s = test::scene("hydrostatic", Preset::physical, 800, {{"hydrostatic_start", hydrostatic}});
    const SimParams& p = s.config.params();
    ReferenceSolver ref(s.config, s.initial);
    ref.density_pressure();
    // Least-squares slope of p against y over particles more than 2 h below the surface.
    double top = -1e300;
    for (const auto& x : s.initial.position) top = std::max(top, x.y);
    double sy = 0, sp = 0, syy = 0, syp = 0, n = 0;
    for (std::size_t i = 0; i < s.initial.size(); ++i) {
      const double y = s.initial.position[i].y, pr = ref.state().pressure[i];
      if (y > top - 2.0 * p.h) continue;
      sy += y, sp += pr, syy += y * y, syp += y * pr, n += 1;
    }
    const double slope = (n * syp - sy * sp) / (n * syy - sy * sy);
    for (int k = 0; k < 300; ++k) ref.step();
    return std::make_pair(-slope / (p.rest_density * 9.81), compute_metrics(s.config, ref.state()).kinetic_energy);
  };
  const auto [slope_hs, ke_hs] = measure(true);
  const auto [slope_uniform, ke_uniform] = measure(false);
  std::printf("[ measured ] hydrostatic N=800: interior dp/dy = %.3f rho0 g (uniform lattice %.3f); kinetic energy "
              "after 300 steps %.3g J (uniform %.3g J)\n",
              slope_hs, slope_uniform, ke_hs, ke_uniform);
  EXPECT_NEAR(slope_hs, 1.0, 0.15);
  EXPECT_LT(std::abs(slope_uniform), 0.15);
  EXPECT_LT(ke_hs, 0.3 * ke_uniform);
  EXPECT_THROW(test::scene("hydrostatic", Preset::physical, 800, {{"hydrostatic_start", 1}}), InvalidInput);
  EXPECT_THROW(test::scene("hydrostatic", Preset::physical, 800, {{"hydrostatic_start", true}, {"gravity", 0.0}}),
               InvalidInput);
}

TEST(CorePhysicalPreset, ThreeDimensionalMassAndViscosity) {
  const Scene s = test::scene("hydrostatic_3d", Preset::physical, 4000);
  const SimParams& p = s.config.params();
  const double dx = s.spacing, h = 2.0 * dx, H = s.fluid_height;
  const double cs = 10.0 * std::sqrt(2.0 * 9.81 * H);
  EXPECT_EQ(p.dimension, 3);
  EXPECT_NEAR(p.mass, 1000.0 * dx * dx * dx / 1.0097752, 1e-6 * p.mass);  // 3D lattice sum at h = 2 dx
  EXPECT_NEAR(middle_density_ratio(s), 1.0, 1e-6);
  EXPECT_NEAR(p.viscosity, 1000.0 * 0.05 * h * cs / (2.0 * (3 + 2)), 1e-6 * p.viscosity);
  EXPECT_NEAR(p.stiffness, cs * cs, 1e-6 * cs * cs);
}

TEST(CorePhysicalPreset, ViscousAndGravityLimitsBindWhenTheyAreSmallest) {
  // A very viscous fluid: 0.125 h^2 / nu is the smallest limit.
  const Scene viscous = test::scene("hydrostatic", Preset::physical, 800, {{"viscosity", 5000.0}});
  const SimParams& a = viscous.config.params();
  EXPECT_NEAR(a.dt, 0.125 * a.h * a.h / (5000.0 / 1000.0), 1e-6 * a.dt);
  // A slow sound speed and a large CFL number: the gravity limit 0.25 sqrt(h / g) binds.
  const Scene slow = test::scene("hydrostatic", Preset::physical, 800,
                                 {{"sound_speed_factor", 0.01}, {"cfl", 10.0}, {"viscosity", 0.0}});
  const SimParams& b = slow.config.params();
  EXPECT_NEAR(b.dt, 0.25 * std::sqrt(b.h / 9.81), 1e-6 * b.dt);
  // Explicit overrides win over every derived value.
  const Scene fixed = test::scene("hydrostatic", Preset::physical, 800,
                                  {{"dt", 1e-5}, {"stiffness", 123.0}, {"mass", 2.0}, {"h", 0.12}});
  EXPECT_EQ(fixed.config->dt, f32(1e-5));
  EXPECT_EQ(fixed.config->stiffness, 123.0);
  EXPECT_EQ(fixed.config->mass, 2.0);
  EXPECT_EQ(fixed.config->h, f32(0.12));
}

// Every built-in scene builds under every preset that applies to it (3D scenes are physical
// only) with its default count, and the paper preset refuses 3D with a clear message.
TEST(CoreBuiltinScenes, BuildUnderEveryApplicablePreset) {
  for (const auto& spec : builtin_scenes()) {
    SCOPED_TRACE(spec.name);
    const std::int64_t n = std::min<std::int64_t>(spec.default_particles, 4000);
    const Scene s = build_scene(spec, Preset::physical, n);
    EXPECT_EQ(static_cast<std::int64_t>(s.initial.size()), n);
    EXPECT_EQ(s.config->dimension, spec.dimension);
    if (spec.dimension == 2) {
      EXPECT_NO_THROW(build_scene(spec, Preset::paper, n));
    } else {
      try {
        build_scene(spec, Preset::paper, n);
        ADD_FAILURE() << "the paper preset accepted a 3D scene";
      } catch (const InvalidInput& e) {
        EXPECT_NE(std::string(e.what()).find("the paper preset is 2D"), std::string::npos) << e.what();
      }
    }
  }
}

}  // namespace
}  // namespace sph
