// The smoothing kernels' constants (core::kernel_constants) against their defining integrals,
// computed here by quadrature from the kernel functions written out below. The test owns the
// functional forms; core owns only the constants, so a wrong constant (or a constant for the
// wrong dimension) cannot agree with the integral by construction.
#include <cmath>
#include <functional>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "core/sim_config.hpp"

namespace sph {
namespace {

constexpr double kPi = std::numbers::pi;

// The kernel functions of the radius r, support h, from core's constants.
struct Kernels {
  KernelConstants k;
  double h;
  double poly6(double r) const {
    const double w = h * h - r * r;
    return r < h ? k.poly6 * w * w * w : 0.0;
  }
  // grad W_spiky = -spiky_grad (h - r)^2 r_hat, so W_spiky = (spiky_grad / 3) (h - r)^3.
  double spiky(double r) const { return r < h ? k.spiky_grad / 3.0 * std::pow(h - r, 3) : 0.0; }
  double viscosity(double r) const {
    if (!(r < h)) return 0.0;
    return k.visc_w * (-r * r * r / (2.0 * h * h * h) + r * r / (h * h) + h / (2.0 * r) - 1.0);
  }
  double viscosity_laplacian(double r) const { return r < h ? k.visc_lap * (h - r) : 0.0; }
};

// Integral of f(|x|) over R^dim by the radial measure (area of the unit sphere times r^(dim-1))
// with the composite midpoint rule, which never evaluates r = 0 (W_visc is singular there).
double radial_integral(const std::function<double(double)>& f, int dim, double h) {
  const int n = 200000;
  const double dr = h / n;
  const double sphere = dim == 2 ? 2.0 * kPi : 4.0 * kPi;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double r = (i + 0.5) * dr;
    sum += f(r) * std::pow(r, dim - 1);
  }
  return sphere * sum * dr;
}

// The same integral as a sum over a Cartesian grid of cells covering [-h, h]^dim (midpoints),
// independent of any assumption about the radial measure.
double cartesian_integral(const std::function<double(double)>& f, int dim, double h) {
  const int n = dim == 2 ? 1600 : 160;  // even: no midpoint at the origin
  const double d = 2.0 * h / n;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = -h + (i + 0.5) * d;
    for (int j = 0; j < n; ++j) {
      const double y = -h + (j + 0.5) * d;
      if (dim == 2) {
        sum += f(std::sqrt(x * x + y * y));
        continue;
      }
      for (int k = 0; k < n; ++k) {
        const double z = -h + (k + 0.5) * d;
        sum += f(std::sqrt(x * x + y * y + z * z));
      }
    }
  }
  return sum * std::pow(d, dim);
}

struct Case {
  int dim;
  double h;
};

class CorePhysicalKernels : public ::testing::TestWithParam<Case> {
 protected:
  Kernels kernels() const {
    return {kernel_constants(KernelNormalization::dimension, GetParam().dim, GetParam().h), GetParam().h};
  }
};

TEST_P(CorePhysicalKernels, EachKernelIntegratesToOneOverItsSupport) {
  const auto [dim, h] = GetParam();
  const Kernels w = kernels();
  const std::pair<const char*, std::function<double(double)>> all[] = {
      {"poly6", [&](double r) { return w.poly6(r); }},
      {"spiky", [&](double r) { return w.spiky(r); }},
      {"viscosity", [&](double r) { return w.viscosity(r); }},
  };
  for (const auto& [name, f] : all) {
    SCOPED_TRACE(name);
    EXPECT_NEAR(radial_integral(f, dim, h), 1.0, 1e-8);
    // The Cartesian midpoint sum converges slowly next to W_visc's h / (2 r) singularity
    // (measured errors: 1.1e-3 in 2D, 1.5e-4 in 3D; below 1e-7 for the smooth kernels).
    const bool singular = std::string(name) == "viscosity";
    EXPECT_NEAR(cartesian_integral(f, dim, h), 1.0, singular ? 2e-3 : 1e-6);
  }
}

// The SPH Laplacian sum_j V_j (f_j - f_i) L(r_ij) is exact for f = |x|^2 (whose Laplacian is
// 2 dim) when the second moment of L is 2 dim: the condition that fixes visc_lap.
TEST_P(CorePhysicalKernels, ViscosityLaplacianHasTheConsistentSecondMoment) {
  const auto [dim, h] = GetParam();
  const Kernels w = kernels();
  const auto moment = [&](double r) { return w.viscosity_laplacian(r) * r * r; };
  EXPECT_NEAR(radial_integral(moment, dim, h), 2.0 * dim, 1e-8);
  EXPECT_NEAR(cartesian_integral(moment, dim, h), 2.0 * dim, 1e-4);
}

// The pressure force uses -spiky_grad (h - r)^2 r_hat as grad W; check it is the derivative of
// the W_spiky that integrates to one (central differences), at a few radii.
TEST_P(CorePhysicalKernels, SpikyGradientIsTheDerivativeOfTheNormalisedKernel) {
  const auto [dim, h] = GetParam();
  const Kernels w = kernels();
  for (double q : {0.1, 0.35, 0.6, 0.9}) {
    const double r = q * h, e = 1e-6 * h;
    const double derivative = (w.spiky(r + e) - w.spiky(r - e)) / (2.0 * e);
    EXPECT_NEAR(derivative, -w.k.spiky_grad * (h - r) * (h - r), 1e-6 * w.k.spiky_grad * h * h) << "r = " << r;
  }
}

INSTANTIATE_TEST_SUITE_P(Dimensions, CorePhysicalKernels,
                         ::testing::Values(Case{2, 0.02}, Case{2, 1.0}, Case{3, 0.05}, Case{3, 1.0}),
                         [](const auto& param_info) {
                           return std::to_string(param_info.param.dim) + "d_h" +
                                  std::to_string(static_cast<int>(param_info.param.h * 1000));
                         });

// In 3D the viscosity Laplacian is exactly the Laplacian of W_visc, f'' + 2 f' / r, which for
// Mueller's kernel reduces to 6 visc_w (h - r) / h^3. In 2D it is not (f'' + f' / r has other
// terms); there the Laplacian is normalised directly, see the test above.
TEST(CorePhysicalKernels3d, ViscosityLaplacianIsTheLaplacianOfTheViscosityKernel) {
  const double h = 0.05;
  const Kernels w{kernel_constants(KernelNormalization::dimension, 3, h), h};
  EXPECT_NEAR(w.k.visc_lap, 6.0 * w.k.visc_w / (h * h * h), 1e-12 * w.k.visc_lap);
  for (double q : {0.2, 0.5, 0.8}) {
    const double r = q * h, e = 1e-4 * h;
    const double f0 = w.viscosity(r), fp = w.viscosity(r + e), fm = w.viscosity(r - e);
    const double laplacian = (fp - 2.0 * f0 + fm) / (e * e) + 2.0 / r * (fp - fm) / (2.0 * e);
    EXPECT_NEAR(laplacian, w.viscosity_laplacian(r), 1e-5 * w.k.visc_lap * h) << "r = " << r;
  }
}

// The paper preset uses Mueller's 3D constants in its 2D model. They are NOT normalised there:
// the 2D integral of its poly6 is 315 / (256 h) (about 61.5 at the paper's h = 0.02), which is
// why a lone particle's own density m W(0) is about 3917, far above rho0 = 1000, and the paper's
// fluid is a compressed, repulsive gas. Reproducing it is the point of the preset.
TEST(CorePaperKernels, MuellerThreeDConstantsAreNotNormalisedInTwoD) {
  const double h = 0.02;
  const Kernels w{kernel_constants(KernelNormalization::mueller_3d, 2, h), h};
  const double poly6_2d = radial_integral([&](double r) { return w.poly6(r); }, 2, h);
  EXPECT_NEAR(poly6_2d, 315.0 / (256.0 * h), 1e-8 * poly6_2d);
  EXPECT_GT(poly6_2d, 50.0);  // far from 1
  EXPECT_NEAR(0.02 * w.poly6(0.0), 3917.0, 1.0);  // the paper's self density
  // The same constants are Mueller's 3D ones and integrate to one in 3D.
  const KernelConstants k3 = kernel_constants(KernelNormalization::dimension, 3, h);
  EXPECT_EQ(w.k.poly6, k3.poly6);
  EXPECT_EQ(w.k.spiky_grad, k3.spiky_grad);
  EXPECT_EQ(w.k.visc_lap, k3.visc_lap);
  EXPECT_NEAR(radial_integral([&](double r) { return w.poly6(r); }, 3, h), 1.0, 1e-8);
}

}  // namespace
}  // namespace sph
