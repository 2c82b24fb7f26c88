// The physical preset's pressure force against independent expectations: the Wendland
// C2 gradient constant integrates back to a normalised kernel in 2D and 3D; its discrete first
// moment on the h = 2 dx lattice (what sets the hydrostatic slope); the symmetric form is exact
// for a linear pressure field on a lattice while the paper's mean form gives half of it; and the
// CPU reference's force on a particle agrees with that hand sum.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "core/reference_solver.hpp"
#include "tests/support.hpp"

namespace sph {
namespace {

// W(r) = integral from r to h of |grad W|, with |grad W| = C q (1 - q)^3 (q = r / h); then the
// volume integral of W, by the midpoint rule in r.
double wendland_volume_integral(int dim, double h) {
  const KernelConstants k = kernel_constants(KernelNormalization::dimension, dim, h);
  const int n = 20000;
  const double dr = h / n;
  double total = 0.0, w = 0.0;
  for (int s = n - 1; s >= 0; --s) {
    const double r = (s + 0.5) * dr;
    const double q = r / h;
    w += k.wendland_grad * q * std::pow(1.0 - q, 3) * dr;  // W at r (from h inwards)
    const double shell = dim == 2 ? 2.0 * std::numbers::pi * r : 4.0 * std::numbers::pi * r * r;
    total += w * shell * dr;
  }
  return total;
}

TEST(ValidationPressureKernel, WendlandGradientIsANormalisedKernelsIn2DAnd3D) {
  for (const double h : {0.1, 0.37}) {
    EXPECT_NEAR(wendland_volume_integral(2, h), 1.0, 1e-3) << "h = " << h;
    EXPECT_NEAR(wendland_volume_integral(3, h), 1.0, 1e-3) << "h = " << h;
  }
}

// The yy component of sum_j V_j (y_j - y_i) grad W_ij over a square lattice of spacing dx with
// h = 2 dx: the continuum value is 1. Spiky's cusp at r = 0 loses 11 %, Wendland's 2.4 %.
double lattice_moment(PressureKernel kernel) {
  const double dx = 0.05, h = 2.0 * dx;
  const KernelConstants k = kernel_constants(KernelNormalization::dimension, 2, h);
  double moment = 0.0;
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j) {
      const double x = i * dx, y = j * dx, r = std::hypot(x, y);
      if (!(r > 0.0 && r < h)) continue;
      const double grad = kernel == PressureKernel::spiky ? k.spiky_grad * (h - r) * (h - r)
                                                          : k.wendland_grad * (r / h) * std::pow(1.0 - r / h, 3);
      moment += dx * dx * y * y * grad / r;
    }
  return moment;
}

TEST(ValidationPressureKernel, LatticeFirstMomentOfTheGradient) {
  EXPECT_NEAR(lattice_moment(PressureKernel::spiky), 0.8865, 5e-4);
  EXPECT_NEAR(lattice_moment(PressureKernel::wendland), 0.9762, 5e-4);
}

// A 9 x 9 lattice (no walls, no gravity, no viscosity) with p = p0 + G y imposed on every
// particle and rho = rho0: the force on the centre particle is -M G (symmetric form) or
// -M G / 2 (paper's mean form) per unit volume, M the lattice moment above.
glm::dvec3 centre_force(PressureForm form, PressureKernel kernel) {
  SimParams p;
  p.dimension = 2;
  p.particles = 81;
  p.h = 0.1;
  p.mass = 1000.0 * 0.05 * 0.05;
  p.rest_density = 1000.0;
  p.stiffness = 100.0;
  p.viscosity = 0.0;
  p.gravity = {0.0, 0.0, 0.0};
  p.dt = 1e-4;
  p.box = {{-1, -1, 0}, {1, 1, 0}};
  p.wall_model = WallModel::clamp_all;
  p.kernels = KernelNormalization::dimension;
  p.pressure_form = form;
  p.pressure_kernel = kernel;
  ParticleState s;
  s.dimension = 2;
  s.resize(81);
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 9; ++j) s.position[static_cast<std::size_t>(9 * j + i)] = {(i - 4) * 0.05, (j - 4) * 0.05, 0.0};
  ReferenceSolver solver(SimConfig(p), s);
  const double G = 2000.0;  // Pa per m
  for (std::size_t k = 0; k < 81; ++k) {
    solver.mutable_state().density[k] = 1000.0;
    solver.mutable_state().pressure[k] = 5000.0 + G * s.position[k].y;
  }
  return solver.forces()[40];  // the centre
}

TEST(ValidationPressureForm, SymmetricIsExactForALinearFieldThePapersHalf) {
  const double G = 2000.0;
  for (const PressureKernel kernel : {PressureKernel::spiky, PressureKernel::wendland}) {
    const double M = lattice_moment(kernel);
    const glm::dvec3 sym = centre_force(PressureForm::symmetric, kernel);
    const glm::dvec3 paper = centre_force(PressureForm::paper_mean, kernel);
    SCOPED_TRACE(to_string(kernel));
    EXPECT_NEAR(sym.x, 0.0, 1e-9 * G);
    EXPECT_NEAR(sym.y, -M * G, 1e-9 * G);
    EXPECT_NEAR(paper.y, -0.5 * M * G, 1e-9 * G);
  }
}

}  // namespace
}  // namespace sph
