// The CPU reference solver (Algorithm 1 with the preset's semantics) against expectations that do
// not come from its own code: momentum conservation of its pair forces, a 3-particle case of the
// paper preset worked out term by term here, the paper's one-wall-per-step rule, and the grid
// neighbour mode against brute force.
#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "core/reference_solver.hpp"
#include "core/scene.hpp"
#include "tests/support.hpp"

namespace sph {
namespace {

constexpr double kPi = std::numbers::pi;
// The paper's wall damping 0.3 as the float every parameter is rounded to.
constexpr double kPaperDamping = static_cast<double>(0.3f);

double rel_norm(const glm::dvec3& v, double scale) { return glm::length(v) / scale; }

// ---- momentum conservation ---------------------------------------------------------------

struct ClusterCase {
  int dim;
  KernelNormalization kernels;
  bool clamp_pressure;
};

SimParams cluster_params(const ClusterCase& c, std::int64_t n) {
  SimParams p;
  p.dimension = c.dim;
  p.particles = n;
  p.h = 0.1;
  p.mass = 1000.0 * std::pow(0.05, c.dim);
  p.rest_density = 1000.0;
  p.stiffness = 100.0;
  p.viscosity = 1.0;
  p.gravity = glm::dvec3(0.0);  // only internal forces
  p.dt = 1e-4;
  p.box = {glm::dvec3(-100.0), glm::dvec3(100.0)};  // no particle comes near a wall
  if (c.dim == 2) p.box.min.z = p.box.max.z = 0.0;
  p.wall_model = WallModel::clamp_all;
  p.clamp_pressure = c.clamp_pressure;
  p.kernels = c.kernels;
  p.neighbor_mode = NeighborMode::brute;
  return p;
}

// A seeded random cluster dense enough for 10-30 neighbours per particle, with random
// velocities so that the viscosity term is active, and densities that vary from particle to
// particle (so pressures differ and, without the clamp, some are negative).
ParticleState random_cluster(int dim, std::size_t n, double side, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pos(0.0, side), vel(-1.0, 1.0);
  ParticleState s;
  s.dimension = dim;
  s.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < dim; ++a) {
      s.position[i][a] = pos(rng);
      s.velocity[i][a] = vel(rng);
    }
  }
  return s;
}

class CoreMomentumConservation : public ::testing::TestWithParam<ClusterCase> {};

// The solver returns force densities F_i; particle i's force is m F_i / rho_i (a_i = F_i / rho_i).
// The symmetric pressure term m^2 (p_i + p_j) / (2 rho_i rho_j) grad W_ij and the viscosity term
// mu m^2 (v_j - v_i) / (rho_i rho_j) lap W_ij are antisymmetric in i, j, so the particle forces
// sum to zero to rounding: momentum is conserved.
TEST_P(CoreMomentumConservation, InternalForcesSumToZero) {
  const ClusterCase c = GetParam();
  const std::size_t n = c.dim == 2 ? 200 : 300;
  const double side = c.dim == 2 ? 0.7 : 0.35;
  const SimConfig config(cluster_params(c, static_cast<std::int64_t>(n)));
  ReferenceSolver solver(config, random_cluster(c.dim, n, side, 20240607 + static_cast<unsigned>(c.dim)));
  solver.density_pressure();
  const auto& state = solver.state();
  const auto& f = solver.forces();

  glm::dvec3 total(0.0), total_density(0.0);
  double magnitude = 0.0, magnitude_density = 0.0;
  int negative_pressure = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3 force = config->mass / state.density[i] * f[i];
    total += force;
    magnitude += glm::length(force);
    total_density += f[i];
    magnitude_density += glm::length(f[i]);
    negative_pressure += state.pressure[i] < 0.0;
  }
  ASSERT_GT(magnitude, 0.0);
  EXPECT_LT(rel_norm(total, magnitude), 1e-13) << "sum of particle forces " << total.x << ", " << total.y << ", "
                                               << total.z << " against sum |F| " << magnitude;
  // The test is not vacuous: the force densities themselves do not cancel (the 1 / rho_i
  // weighting matters), and without the clamp some pressures are negative.
  EXPECT_GT(rel_norm(total_density, magnitude_density), 1e-4);
  if (!c.clamp_pressure) {
    EXPECT_GT(negative_pressure, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Clusters, CoreMomentumConservation,
    ::testing::Values(ClusterCase{2, KernelNormalization::dimension, true},
                      ClusterCase{2, KernelNormalization::dimension, false},
                      ClusterCase{2, KernelNormalization::mueller_3d, true},
                      ClusterCase{3, KernelNormalization::dimension, true},
                      ClusterCase{3, KernelNormalization::dimension, false}),
    [](const auto& param_info) {
      return std::to_string(param_info.param.dim) + "d_" + std::string(to_string(param_info.param.kernels)) +
             (param_info.param.clamp_pressure ? "_clamped" : "_unclamped");
    });

// Two particles at rest: equal and opposite particle forces along the line between them,
// repulsive for positive pressure.
TEST(CorePairForces, EqualOppositeAndRepulsive) {
  SimParams p = cluster_params({2, KernelNormalization::dimension, true}, 2);
  p.rest_density = 1.0;  // both pressures positive
  ParticleState s;
  s.dimension = 2;
  s.resize(2);
  s.position[0] = {0.0, 0.0, 0.0};
  s.position[1] = {0.03, 0.04, 0.0};
  ReferenceSolver solver{SimConfig(p), s};
  solver.density_pressure();
  const auto& f = solver.forces();
  const auto& st = solver.state();
  ASSERT_GT(st.pressure[0], 0.0);
  const glm::dvec3 f0 = p.mass / st.density[0] * f[0], f1 = p.mass / st.density[1] * f[1];
  EXPECT_LT(glm::length(f0 + f1), 1e-14 * glm::length(f0));
  const glm::dvec3 away = glm::normalize(s.position[0] - s.position[1]);
  EXPECT_NEAR(glm::dot(glm::normalize(f0), away), 1.0, 1e-14);
}

// ---- a 3-particle case of the paper preset, by hand ----------------------------------------

// Positions and velocities exactly representable in float (multiples of u = 2^-8), so that the
// scene's float rounding leaves them unchanged. A sits u from the left wall moving into it; B
// and C are its neighbours (all three pairs within h = 0.02).
constexpr double u = 1.0 / 256.0;

SceneSpec three_particles() {
  SceneSpec s;
  s.name = "three";
  s.dimension = 2;
  s.box = {{-1, -1, 0}, {1, 1, 0}};
  s.spacing = 0.01;  // the paper's: h = 2 * 0.01, m = 0.02
  s.particles = {{{-1 + u, 0, 0}, {-40, 0, 0}}, {{-1 + 3 * u, 0, 0}, {8, 0, 0}}, {{-1 + 2 * u, 2 * u, 0}, {0, -16, 0}}};
  return s;
}

// Algorithm 1 written out for three particles from the paper's formulas (the README's
// `paper` preset), pair by pair.
struct HandComputation {
  SimParams p;
  glm::dvec3 x[3], v[3];
  double rho[3], pressure[3];
  glm::dvec3 force[3], v_new[3], x_new[3];

  HandComputation(const SimParams& params, const SceneSpec& spec) : p(params) {
    for (int i = 0; i < 3; ++i) {
      x[i] = spec.particles[static_cast<std::size_t>(i)].position;
      v[i] = spec.particles[static_cast<std::size_t>(i)].velocity;
    }
    const double h = p.h;
    const double poly6 = 315.0 / (64.0 * kPi * std::pow(h, 9));  // Mueller's 3D constants
    const double spiky = 45.0 / (kPi * std::pow(h, 6));
    const double visc = 45.0 / (kPi * std::pow(h, 6));
    auto W = [&](double r) { return r < h ? poly6 * std::pow(h * h - r * r, 3) : 0.0; };
    for (int i = 0; i < 3; ++i) {
      rho[i] = p.mass * W(0.0);  // self
      for (int j = 0; j < 3; ++j)
        if (j != i) rho[i] += p.mass * W(glm::length(x[i] - x[j]));
      pressure[i] = p.stiffness * (rho[i] - p.rest_density);
      if (p.clamp_pressure && pressure[i] < 0.0) pressure[i] = 0.0;
    }
    for (int i = 0; i < 3; ++i) {
      glm::dvec3 fp(0.0), fv(0.0);
      for (int j = 0; j < 3; ++j) {
        if (j == i) continue;
        const glm::dvec3 d = x[i] - x[j];
        const double r = glm::length(d);
        // -(m (p_i + p_j) / (2 rho_j)) grad W with grad W = -spiky (h - r)^2 d / r
        fp += p.mass * (pressure[i] + pressure[j]) / (2.0 * rho[j]) * spiky * (h - r) * (h - r) / r * d;
        fv += p.viscosity * p.mass * (v[j] - v[i]) / rho[j] * visc * (h - r);
      }
      force[i] = fp + fv + rho[i] * p.gravity;
      v_new[i] = v[i] + p.dt * force[i] / rho[i];
      x_new[i] = x[i] + p.dt * v_new[i];
    }
  }
};

void expect_vec_near(const glm::dvec3& actual, const glm::dvec3& expected, double tol, const char* what, int i) {
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(actual[a], expected[a], tol) << what << " of particle " << i << ", axis " << "xyz"[a];
}

TEST(CorePaperThreeParticles, DensityPressureForcesStepAndWallByHand) {
  const SceneSpec spec = three_particles();
  const Scene scene = build_scene(spec, Preset::paper, std::nullopt);
  const SimParams& p = scene.config.params();
  // The paper's constants (rounded to float like every parameter).
  EXPECT_EQ(p.h, static_cast<double>(0.02f));
  EXPECT_EQ(p.mass, static_cast<double>(0.02f));
  EXPECT_EQ(p.stiffness, 2000.0);
  EXPECT_EQ(p.viscosity, 3000.0);
  EXPECT_EQ(p.gravity.y, static_cast<double>(-9806.65f));
  EXPECT_EQ(p.dt, static_cast<double>(1e-4f));
  EXPECT_EQ(p.wall_damping, kPaperDamping);
  const HandComputation hand(p, spec);

  ReferenceSolver solver(scene.config, scene.initial);
  solver.density_pressure();
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    EXPECT_NEAR(solver.state().density[k], hand.rho[i], 1e-12 * hand.rho[i]) << "density " << i;
    EXPECT_NEAR(solver.state().pressure[k], hand.pressure[i], 1e-12 * hand.pressure[i]) << "pressure " << i;
    EXPECT_GT(hand.pressure[i], 0.0);  // the paper's self density alone (3917) exceeds rho0
  }
  const auto& f = solver.forces();
  for (int i = 0; i < 3; ++i)
    expect_vec_near(f[static_cast<std::size_t>(i)], hand.force[i], 1e-10 * glm::length(hand.force[i]), "force", i);

  solver.integrate();
  const auto& st = solver.state();
  // A crosses the left wall: clamped onto it, its x velocity reversed and damped by 0.3 (as a
  // float, like every parameter).
  ASSERT_LT(hand.x_new[0].x, -1.0);
  EXPECT_EQ(st.position[0].x, -1.0);
  EXPECT_NEAR(st.position[0].y, hand.x_new[0].y, 1e-14);
  EXPECT_NEAR(st.velocity[0].x, -kPaperDamping * hand.v_new[0].x, 1e-10 * std::abs(hand.v_new[0].x));
  EXPECT_NEAR(st.velocity[0].y, hand.v_new[0].y, 1e-10 * glm::length(hand.v_new[0]));
  for (int i = 1; i < 3; ++i) {
    ASSERT_GT(hand.x_new[i].x, -1.0);
    expect_vec_near(st.position[static_cast<std::size_t>(i)], hand.x_new[i], 1e-14, "position", i);
    expect_vec_near(st.velocity[static_cast<std::size_t>(i)], hand.v_new[i], 1e-10 * glm::length(hand.v_new[i]),
                    "velocity", i);
  }
}

// The pressure clamp: with a rest density between C's density and A's, C's pressure is clamped
// to zero (and negative without the clamp) while A's stays positive; forces follow.
TEST(CorePaperThreeParticles, PressureClampByHand) {
  const SceneSpec spec = three_particles();
  const HandComputation unclamped_probe(build_scene(spec, Preset::paper, std::nullopt).config.params(), spec);
  // A and B are 2u apart, C is sqrt(5)u from both: rho_A = rho_B > rho_C.
  ASSERT_GT(unclamped_probe.rho[0], unclamped_probe.rho[2]);
  const double rest = static_cast<float>(0.5 * (unclamped_probe.rho[0] + unclamped_probe.rho[2]));
  for (bool clamp : {true, false}) {
    SCOPED_TRACE(clamp ? "clamped" : "unclamped");
    const Scene scene = build_scene(spec, Preset::paper, std::nullopt,
                                    {{"rest_density", rest}, {"clamp_pressure", clamp}});
    const HandComputation hand(scene.config.params(), spec);
    EXPECT_GT(hand.pressure[0], 0.0);
    if (clamp) {
      EXPECT_EQ(hand.pressure[2], 0.0);
    } else {
      EXPECT_LT(hand.pressure[2], 0.0);
    }
    ReferenceSolver solver(scene.config, scene.initial);
    solver.density_pressure();
    for (int i = 0; i < 3; ++i) {
      const auto k = static_cast<std::size_t>(i);
      EXPECT_NEAR(solver.state().pressure[k], hand.pressure[i], 1e-9 * std::abs(hand.pressure[0])) << i;
    }
    const auto& f = solver.forces();
    for (int i = 0; i < 3; ++i)
      expect_vec_near(f[static_cast<std::size_t>(i)], hand.force[i], 1e-10 * glm::length(hand.force[i]), "force", i);
  }
}

// ---- walls ---------------------------------------------------------------------------------

SimParams box_params(WallModel model, int dim = 2) {
  SimParams p;
  p.dimension = dim;
  p.box = {{-1, -1, dim == 3 ? -1 : 0}, {1, 1, dim == 3 ? 1 : 0}};
  p.wall_model = model;
  p.wall_damping = 0.3;
  return p;
}

TEST(CoreWalls, PaperRuleCorrectsOneWallPerCallInTheOriginalOrder) {
  const SimParams p = box_params(WallModel::paper_one_wall);
  // Past x max and y min: x first (x < min, x > max, y < min, y > max).
  glm::dvec3 x(1.5, -1.25, 0.0), v(2.0, -4.0, 0.0);
  ReferenceSolver::apply_walls(p, x, v);
  EXPECT_EQ(x, glm::dvec3(1.0, -1.25, 0.0));
  EXPECT_EQ(v, glm::dvec3(-0.6, -4.0, 0.0));
  ReferenceSolver::apply_walls(p, x, v);
  EXPECT_EQ(x, glm::dvec3(1.0, -1.0, 0.0));
  EXPECT_EQ(v, glm::dvec3(-0.6, 1.2, 0.0));
  // Inside: untouched, velocity included.
  ReferenceSolver::apply_walls(p, x, v);
  EXPECT_EQ(v, glm::dvec3(-0.6, 1.2, 0.0));
  // 3D: z comes after y.
  const SimParams p3 = box_params(WallModel::paper_one_wall, 3);
  glm::dvec3 x3(0.0, 1.5, -2.0), v3(0.0, 1.0, -1.0);
  ReferenceSolver::apply_walls(p3, x3, v3);
  EXPECT_EQ(x3, glm::dvec3(0.0, 1.0, -2.0));
  ReferenceSolver::apply_walls(p3, x3, v3);
  EXPECT_EQ(x3, glm::dvec3(0.0, 1.0, -1.0));
  EXPECT_EQ(v3, glm::dvec3(0.0, -0.3, 0.3));
}

TEST(CoreWalls, ClampAllCorrectsEveryWallAtOnce) {
  const SimParams p = box_params(WallModel::clamp_all, 3);
  glm::dvec3 x(-1.5, 1.25, 3.0), v(-2.0, 4.0, 1.0);
  ReferenceSolver::apply_walls(p, x, v);
  EXPECT_EQ(x, glm::dvec3(-1.0, 1.0, 1.0));
  EXPECT_EQ(v, glm::dvec3(0.6, -1.2, -0.3));
}

// One particle past a corner of the paper's box (outside in x and y after its first step). With
// the paper's rule the first step fixes x only and the second fixes y; with clamp_all the first
// step fixes both.
TEST(CoreWalls, CornerTakesTwoStepsUnderThePaperRuleAndOneWithClampAll) {
  SceneSpec s;
  s.name = "corner";
  s.box = {{-1, -1, 0}, {1, 1, 0}};
  s.spacing = 0.01;
  s.particles = {{{-1 + u, -1 + u, 0}, {-100, -100, 0}}};
  auto inside = [](const glm::dvec3& x) { return x.x >= -1 && x.x <= 1 && x.y >= -1 && x.y <= 1; };

  const Scene paper = build_scene(s, Preset::paper, std::nullopt);
  ReferenceSolver one_wall(paper.config, paper.initial);
  one_wall.step();
  const auto& a = one_wall.state();
  EXPECT_EQ(a.position[0].x, -1.0);
  EXPECT_LT(a.position[0].y, -1.0) << "y is left for a later step";
  EXPECT_NEAR(a.velocity[0].x, 100.0 * kPaperDamping, 1e-9);  // reversed and damped
  EXPECT_LT(a.velocity[0].y, -100.0);  // still falling: gravity, no correction yet
  EXPECT_FALSE(inside(a.position[0]));
  one_wall.step();
  EXPECT_TRUE(inside(one_wall.state().position[0]));
  EXPECT_EQ(one_wall.state().position[0].y, -1.0);
  EXPECT_GT(one_wall.state().velocity[0].y, 0.0);

  const Scene clamp = build_scene(s, Preset::paper, std::nullopt, {{"wall_model", "clamp_all"}});
  ReferenceSolver all_walls(clamp.config, clamp.initial);
  all_walls.step();
  EXPECT_TRUE(inside(all_walls.state().position[0]));
  EXPECT_EQ(all_walls.state().position[0], glm::dvec3(-1.0, -1.0, 0.0));
}

// ---- neighbour modes -------------------------------------------------------------------------

// The grid visits exactly the pairs brute force finds (in another order), so densities and
// forces agree to rounding, and a short trajectory stays together far below h.
TEST(CoreNeighborModes, GridAgreesWithBruteForce) {
  for (Preset preset : {Preset::paper, Preset::physical}) {
    SCOPED_TRACE(std::string(to_string(preset)));
    const Scene brute = test::scene("dam_break", preset, 1500, {{"neighbor", "brute"}});
    const Scene grid = test::scene("dam_break", preset, 1500, {{"neighbor", "grid"}});
    ReferenceSolver a(brute.config, brute.initial), b(grid.config, grid.initial);
    ASSERT_FALSE(a.uses_grid());
    ASSERT_TRUE(b.uses_grid());
    for (int s = 0; s < 40; ++s) {
      a.step();
      b.step();
    }
    a.density_pressure();
    b.density_pressure();
    const auto& fa = a.forces();
    const auto& fb = b.forces();
    double max_pos = 0.0, max_rho = 0.0, max_force = 0.0, force_scale = 0.0;
    for (std::size_t i = 0; i < fa.size(); ++i) {
      max_pos = std::max(max_pos, glm::length(a.state().position[i] - b.state().position[i]));
      max_rho = std::max(max_rho, std::abs(a.state().density[i] / b.state().density[i] - 1.0));
      max_force = std::max(max_force, glm::length(fa[i] - fb[i]));
      force_scale = std::max(force_scale, glm::length(fa[i]));
    }
    EXPECT_LT(max_pos, 1e-9 * brute.config->h);
    EXPECT_LT(max_rho, 1e-9);
    EXPECT_LT(max_force, 1e-9 * force_scale);
  }
}

}  // namespace
}  // namespace sph
