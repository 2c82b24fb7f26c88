// The boundary-particle wall models' lattice (core/boundary_particles.hpp) and their pressure
// extrapolation in the CPU reference, against values worked out by hand.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "core/boundary_particles.hpp"
#include "core/error.hpp"
#include "core/reference_solver.hpp"
#include "tests/support.hpp"

namespace sph {
namespace {

SimParams params_2d(double width, double height, double dx, double h) {
  SimParams p;
  p.dimension = 2;
  p.box = {{0.0, 0.0, 0.0}, {width, height, 0.0}};
  p.rest_density = 1000.0;
  p.mass = p.rest_density * dx * dx;
  p.h = h;
  p.particles = 1;
  return p;
}

// A box of whole spacings: 20 x 10 cells of 0.05, h = 2 dx, so 2 layers a wall: a frame of
// 24 x 14 - 20 x 10 = 136 particles, every one outside the box and within 2 spacings of it, at
// the cells' centres, each of the fluid's mass.
TEST(BoundaryParticles, TheLatticeFramesTheBoxInLayersAsDeepAsTheSupport) {
  const SimParams p = params_2d(1.0, 0.5, 0.05, 0.1);
  const BoundaryLattice b = boundary_lattice(p);
  EXPECT_EQ(b.layers, 2);
  ASSERT_EQ(b.position.size(), 24u * 14u - 20u * 10u);
  EXPECT_NEAR(b.mass, p.mass, 1e-12 * p.mass);
  EXPECT_NEAR(b.spacing.x, 0.05, 1e-15);
  EXPECT_NEAR(b.spacing.y, 0.05, 1e-15);
  for (const glm::dvec3& x : b.position) {
    const bool outside = x.x < 0.0 || x.x > 1.0 || x.y < 0.0 || x.y > 0.5;
    EXPECT_TRUE(outside) << x.x << ", " << x.y;
    EXPECT_GT(x.x, -0.1);
    EXPECT_LT(x.x, 1.1);
    EXPECT_GT(x.y, -0.1);
    EXPECT_LT(x.y, 0.6);
    // On the lattice of cell centres: (i + 1/2) dx from the box's corner.
    EXPECT_NEAR(std::fmod(x.x / 0.05 + 100.5, 1.0), 0.0, 1e-9);
    EXPECT_NEAR(std::fmod(x.y / 0.05 + 100.5, 1.0), 0.0, 1e-9);
  }
  // A support of 4 spacings: 4 layers. A width that is no whole number of spacings: the cells
  // stretch to tile it (1.02 / 0.05 = 20.4 -> 20 cells of 0.051), and each particle's mass is
  // its cell's.
  const BoundaryLattice deep = boundary_lattice(params_2d(1.02, 0.5, 0.05, 0.2));
  EXPECT_EQ(deep.layers, 4);
  EXPECT_NEAR(deep.spacing.x, 0.051, 1e-12);
  EXPECT_EQ(deep.position.size(), 28u * 18u - 20u * 10u);
  EXPECT_NEAR(deep.mass, 1000.0 * 0.051 * 0.05, 1e-9);
}

// The extrapolated pressure of a wall particle is the Shepard mean of the fluid's pressure plus
// the weight of the fluid between them: fluid in one row at height y_f with pressure p_f over a
// wall particle at y_w gives p_f + rho g (y_f - y_w) whatever the kernel's weights. No slip: the
// wall particle moves against the fluid's mean velocity.
TEST(BoundaryParticles, TheWallTakesTheFluidsPressurePlusItsWeightAndOpposesItsVelocity) {
  // h = 0.12: three layers, of which the first two lie within h of the row.
  SimParams p = params_2d(1.0, 1.0, 0.05, 0.12);
  p.wall_model = WallModel::boundary_no_slip;
  p.stiffness = 100.0;
  p.gravity = glm::dvec3(0.0, -9.81, 0.0);
  p.dt = 1e-4;
  p.viscosity = 0.0;
  p.neighbor_mode = NeighborMode::brute;
  p.density_model = DensityModel::continuity;  // the densities stay the state's
  p.clamp_pressure = false;
  // One row of fluid 0.025 above the floor, at rho0 (1 + 0.01): p = 100 * 10 = 1000 Pa.
  ParticleState s;
  s.dimension = 2;
  for (int i = 0; i < 20; ++i) {
    s.position.push_back({0.025 + 0.05 * i, 0.025, 0.0});
    s.velocity.push_back({0.5, 0.0, 0.0});
  }
  p.particles = static_cast<std::int64_t>(s.position.size());
  s.density.assign(s.position.size(), 1010.0);
  s.pressure.assign(s.position.size(), 0.0);
  ReferenceSolver solver{SimConfig(p), s};
  solver.density_pressure();
  const BoundaryLattice* b = solver.boundary();
  ASSERT_NE(b, nullptr);
  int checked = 0;
  for (std::size_t w = 0; w < b->position.size(); ++w) {
    const glm::dvec3 x = b->position[w];
    if (!(x.y < 0.0 && x.x > 0.3 && x.x < 0.7)) continue;  // under the row, away from its ends
    if (x.y < -0.1) {  // the third layer: 0.15 from the row, beyond h
      EXPECT_EQ(solver.boundary_pressure()[w], 0.0);
      continue;
    }
    // The state's pressure after density_pressure: rho advanced by dt times its rate (the row
    // moves uniformly along the floor, so every rate is the walls' alone, the same along it).
    const double pf = solver.state().pressure[10];
    const double rho_f = solver.state().density[10];
    const double expected = pf + rho_f * 9.81 * (0.025 - x.y);
    EXPECT_NEAR(solver.boundary_pressure()[w], expected, 1e-9 * expected) << "at y = " << x.y;
    EXPECT_NEAR(solver.boundary_density()[w], p.rest_density + expected / p.stiffness, 1e-9);
    EXPECT_NEAR(solver.boundary_velocity()[w].x, -0.5, 1e-12);
    ++checked;
  }
  EXPECT_EQ(b->layers, 3);
  EXPECT_EQ(checked, 2 * 8);  // two layers, 8 columns between x = 0.3 and 0.7
  // Far from the fluid: no weight, zero pressure, rest density.
  for (std::size_t w = 0; w < b->position.size(); ++w)
    if (b->position[w].y > 1.0) {
      EXPECT_EQ(solver.boundary_pressure()[w], 0.0);
      EXPECT_EQ(solver.boundary_density()[w], p.rest_density);
    }
}

// The GPU kernels have no boundary particles: a load there is refused by name.
TEST(BoundaryParticles, TheGpuProgramRefusesThem) {
  SimParams p = params_2d(1.0, 1.0, 0.05, 0.1);
  p.wall_model = WallModel::boundary_free_slip;
  p.dt = 1e-4;
  p.particles = 4;
  try {
    const kernels::Program program(SimConfig(p), DeviceInfo{});
    FAIL() << "expected a refusal";
  } catch (const Unsupported& e) {
    EXPECT_NE(std::string(e.what()).find("wall_model=boundary_free_slip runs on the cpu backend only"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace sph
