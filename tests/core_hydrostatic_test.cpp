// The physical preset's hydrostatic column (scene `hydrostatic`) on the CPU reference: after
// settling, the density is within 1% of rho0 below the free surface and the pressure grows
// linearly with depth at the rate the pressure-force discretisation predicts: rho0 g with the
// physical preset's symmetric form, Wendland gradient and mirror walls, about 2.5 rho0 g with
// the paper's form (an option).
//
// How it settles: 800 particles (40 x 20, dx = 0.05 m, h = 0.1 m, a column 1 m deep in a 2 m
// wide box) start on a lattice at rest and fall into hydrostatic compression; the start-up
// sound waves are damped by raising the artificial viscosity from its default alpha = 0.05 to
// alpha = 1 (the `viscosity_alpha` override; the paper's form at 0.3) and waiting 2.5 s (about 110
// sound crossings of the column, 4810 steps of the CFL dt); then three windows 0.5 s apart must
// all pass, each the mean of 8 snapshots over one period 4 H / c of the column's breathing (what
// is left of that mode swings a single snapshot's slope by up to +-0.2 rho0 g, see below).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "core/metrics.hpp"
#include "core/reference_solver.hpp"
#include "tests/support.hpp"

namespace sph {
namespace {

struct Sample {
  double time = 0.0;
  double top = 0.0;             // highest particle
  int interior = 0;             // particles at least 2 h below it
  double mean_dev_pct = 0.0;    // mean |rho / rho0 - 1| over them
  double max_dev_pct = 0.0;
  double slope = 0.0;           // -dp/dy of the layer means, in units of rho0 g
  double fit_residual = 0.0;    // RMS residual of the linear fit over its largest value
  double physical_error = 0.0;  // RMS(p - rho0 g (H - y)) / (rho0 g H) over the layers
};

// Measures a window of snapshots: densities per snapshot (mean of the means, max of the maxima),
// the pressure profile from layer means over all of them.
Sample measure(const Scene& scene, const std::vector<ParticleState>& window, double time) {
  const SimParams& p = scene.config.params();
  const double g = -p.gravity.y;
  Sample out;
  out.time = time;
  out.top = p.box.min.y;
  double sum = 0.0;
  std::size_t counted = 0;
  for (const ParticleState& w : window) {
    double top = p.box.min.y;
    for (const auto& x : w.position) top = std::max(top, x.y);
    out.top = std::max(out.top, top);
    const auto rho = density_at_positions(scene.config, w);
    out.interior = 0;  // the last snapshot's
    for (std::size_t i = 0; i < w.size(); ++i) {
      if (w.position[i].y > top - 2.0 * p.h) continue;
      const double dev = std::abs(rho[i] / p.rest_density - 1.0) * 100.0;
      sum += dev;
      out.max_dev_pct = std::max(out.max_dev_pct, dev);
      ++out.interior;
      ++counted;
    }
  }
  out.mean_dev_pct = sum / static_cast<double>(counted);
  const ParticleState& s = window.front();

  // Pressure by horizontal layers of height h (the mean removes the particle-scale noise),
  // from h above the floor (below that the floor truncates the kernel: there are no boundary
  // particles) up to 2 h below the surface.
  // The surface of the exact column is where its volume ends (N particles of dx^2 over the box's
  // width): the highest particle alone would move it with every surface particle's hop.
  const double surface = p.box.min.y + static_cast<double>(s.size()) * (p.mass / p.rest_density) /
                                           (p.box.max.x - p.box.min.x);
  const int layers = static_cast<int>((surface - 2.0 * p.h - p.box.min.y) / p.h);
  std::vector<double> y(static_cast<std::size_t>(layers)), mean(y.size(), 0.0);
  std::vector<int> count(y.size(), 0);
  for (const ParticleState& w : window)
    for (std::size_t i = 0; i < w.size(); ++i) {
      const int l = static_cast<int>((w.position[i].y - p.box.min.y) / p.h);
      if (l < 1 || l >= layers) continue;
      mean[static_cast<std::size_t>(l)] += w.pressure[i];
      ++count[static_cast<std::size_t>(l)];
    }
  double sy = 0, sp = 0, syy = 0, syp = 0, physical2 = 0;
  int used = 0;
  for (std::size_t l = 0; l < y.size(); ++l) {
    if (count[l] == 0) continue;
    y[l] = p.box.min.y + (static_cast<double>(l) + 0.5) * p.h;
    mean[l] /= count[l];
    sy += y[l], sp += mean[l], syy += y[l] * y[l], syp += y[l] * mean[l];
    const double exact = p.rest_density * g * (surface - y[l]);
    physical2 += (mean[l] - exact) * (mean[l] - exact);
    ++used;
  }
  const double slope = (used * syp - sy * sp) / (used * syy - sy * sy);
  const double intercept = (sp - slope * sy) / used;
  double residual2 = 0.0, largest = 0.0;
  for (std::size_t l = 0; l < y.size(); ++l) {
    if (count[l] == 0) continue;
    const double r = mean[l] - (intercept + slope * y[l]);
    residual2 += r * r;
    largest = std::max(largest, std::abs(mean[l]));
  }
  const double depth = surface - p.box.min.y;
  out.slope = -slope / (p.rest_density * g);
  out.fit_residual = std::sqrt(residual2 / used) / largest;
  out.physical_error = std::sqrt(physical2 / used) / (p.rest_density * g * depth);
  return out;
}

// Settles the column (overrides on top of the physical preset) under a raised artificial
// viscosity and measures it in windows starting at 2.5, 3 and 3.5 s.
std::vector<Sample> settle(const Overrides& extra, double alpha) {
  Overrides o = extra;
  o["viscosity_alpha"] = alpha;
  o["neighbor"] = "grid";
  const Scene scene = test::scene("hydrostatic", Preset::physical, 800, o);
  const SimParams& p = scene.config.params();
  EXPECT_EQ(scene.spacing, 0.05);
  const double depth = 1.0;  // 40 x 20 particles at 0.05 m
  const double period = 4.0 * depth / std::sqrt(p.stiffness);
  ReferenceSolver solver(scene.config, scene.initial);
  std::int64_t step = 0;
  std::vector<Sample> out;
  for (double start : {2.5, 3.0, 3.5}) {
    std::vector<ParticleState> window;
    for (int k = 0; k < 8; ++k) {
      while (static_cast<double>(step) * p.dt < start + k * period / 8.0) {
        solver.step();
        ++step;
      }
      window.push_back(solver.state());
    }
    const Sample m = measure(scene, window, start);
    std::printf("[ measured ] hydrostatic N=800 %s/%s/%s window t=%.3f s + %.3f s (to step %lld): %d interior particles, "
                "mean density deviation %.3f %% (max %.3f %%), pressure slope %.3f rho0 g (linear-fit residual %.3f), "
                "RMS(p - rho0 g (H - y)) = %.3f rho0 g H\n",
                std::string(to_string(p.wall_model)).c_str(), std::string(to_string(p.pressure_form)).c_str(),
                std::string(to_string(p.pressure_kernel)).c_str(), m.time, period, static_cast<long long>(step),
                m.interior, m.mean_dev_pct, m.max_dev_pct, m.slope, m.fit_residual, m.physical_error);
    out.push_back(m);
  }
  return out;
}

// The physical preset: mirror walls (no slip), the symmetric pressure force and the Wendland
// gradient carry p = rho0 g (H - y). The slope is 1.05-1.07 rho0 g, not 1: the Wendland gradient's
// discrete first moment on the settled (no longer square) lattice is about 0.95 of the
// continuum's, so equilibrium needs a steeper pressure (0.976 on the initial lattice, see
// tests/validation_pressure_test.cpp); studies/README.md has the goal's measurement.
// It settles at alpha = 1 (no-slip walls, the default, measured 1.060 rho0 g and 3.6 % in all
// three windows). Free-slip walls damp the column's breathing only through the viscosity: there
// single snapshots 0.25 s apart swing 0.94-1.34 rho0 g (profile error 0.7-28 %) with what is
// left of the mode, and the windows average it out over one period (1.06 rho0 g, 3.4-3.9 %).
TEST(CoreHydrostaticColumn, SettlesWithinOnePercentOfRestDensity) {
  for (const Sample& m : settle({}, 1.0)) {
    SCOPED_TRACE(testing::Message() << "t = " << m.time);
    EXPECT_GT(m.interior, 500);  // the interior is most of the column
    EXPECT_LT(m.mean_dev_pct, 1.0);
    EXPECT_LT(m.fit_residual, 0.05);  // pressure is a linear function of depth...
    EXPECT_GT(m.slope, 0.95);         // ...at the physical rate
    EXPECT_LT(m.slope, 1.12);
    EXPECT_LT(m.physical_error, 0.05);
  }
}

// The same column on boundary particles (no slip) instead of mirror images: the same goals. The
// layers under the floor carry the fluid's pressure extrapolated with its weight, so the floor
// holds the column without images; their pressure under the column's middle is the profile
// continued below the floor (within 5 % of the fitted line's value there).
TEST(CoreHydrostaticColumn, SettlesOnBoundaryParticlesWithinOnePercentOfRestDensity) {
  for (const Sample& m : settle({{"wall_model", "boundary_no_slip"}}, 1.0)) {
    SCOPED_TRACE(testing::Message() << "t = " << m.time);
    EXPECT_GT(m.interior, 500);
    EXPECT_LT(m.mean_dev_pct, 1.0);
    EXPECT_LT(m.fit_residual, 0.05);
    EXPECT_GT(m.slope, 0.95);
    EXPECT_LT(m.slope, 1.12);
    EXPECT_LT(m.physical_error, 0.05);
  }
}

// The physical preset's earlier pressure form, kept as an option: the paper's pressure force
// -sum_j m (p_i + p_j) / (2 rho_j) grad W_ij with the spiky gradient and clamped walls. In the
// bulk sum_j (m / rho_j) grad W_ij vanishes, so the force is -(1/2) sum_j (m / rho_j) p_j grad W_ij:
// half the SPH pressure gradient. That gradient sum itself returns M times the continuum
// gradient, M its discrete first moment: 0.886 on the initial square lattice with h = 2 dx (the
// lattice sum below), less once the particles rearrange. Equilibrium with gravity thus needs
// dp/dy = -(2 / M) rho0 g (2.26 rho0 g or more), not -rho0 g (measured slope 2.5 to 2.7).
TEST(CoreHydrostaticColumn, PapersPressureFormCarriesTwiceThePressure) {
  for (const Sample& m : settle({{"pressure_form", "paper_mean"}, {"pressure_kernel", "spiky"}, {"wall_model", "clamp_all"}},
                                0.3)) {
    SCOPED_TRACE(testing::Message() << "t = " << m.time);
    EXPECT_LT(m.mean_dev_pct, 1.0);
    EXPECT_LT(m.fit_residual, 0.05);
    EXPECT_GT(m.slope, 1.8);
    EXPECT_LT(m.slope, 3.0);
  }
}

// The lattice factor used above: sum_j (y_j - y_i)^2 |grad W|(r) / r over a square lattice of
// spacing dx with h = 2 dx (the spiky gradient normalised in 2D) is the yy component of the
// gradient sum's first moment; the continuum integral is exactly 1.
TEST(CoreHydrostaticColumn, LatticeGradientMomentIsPointEightEightSix) {
  const double dx = 0.05, h = 2.0 * dx;
  const KernelConstants k = kernel_constants(KernelNormalization::dimension, 2, h);
  double moment = 0.0;
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j) {
      const double x = i * dx, y = j * dx, r = std::hypot(x, y);
      if (r > 0.0 && r < h) moment += dx * dx * y * y * k.spiky_grad * (h - r) * (h - r) / r;
    }
  EXPECT_NEAR(moment, 0.886, 0.001);
}

}  // namespace
}  // namespace sph
