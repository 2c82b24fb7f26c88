#pragma once
// The two presets. `paper` runs the paper programs' kernels and constants (to float rounding;
// their own initial layout is the scene option layout=authors, see README "Presets");
// `physical` is a weakly compressible SPH in SI units with kernels normalised for the dimension
// and stiffness and time step derived from the scene.
#include "core/scene.hpp"

namespace sph {

struct PresetInputs {
  int dimension = 2;
  double spacing = 0.0;       // lattice spacing dx
  double fluid_height = 0.0;  // highest fluid particle above the floor
  double max_initial_speed = 0.0;
  Box box;
  std::int64_t particles = 0;
};

// Scalars a preset derives, reported with every run so users see where the numbers came from.
struct DerivedQuantities {
  double v_max = 0.0;        // sqrt(2 g H), or the largest initial speed if larger
  double sound_speed = 0.0;  // sqrt(stiffness)
  double cfl_dt = 0.0;       // dt the CFL rule gives (lambda h / (c + v_max)) and the other limits
};

// Preset values, then the overrides, then whatever is derived from them (mass from spacing,
// stiffness from the sound speed, dt from the CFL rule) unless that was itself overridden.
SimParams make_params(Preset preset, const PresetInputs& in, const OverrideValues& overrides,
                      DerivedQuantities* derived = nullptr);

// The wall model a preset and its overrides give (paper: paper_one_wall, physical:
// mirror_no_slip); build_scene needs it before the particles are placed (see LatticeBlock).
WallModel wall_model_for(Preset preset, const OverrideValues& overrides);

// The density sum of the kernel over an infinite square (cubic) lattice of spacing dx, per unit
// mass density: sum_j W(|x_j|) dx^dim for the configuration's h, dimension and normalisation.
// The physical preset's mass is rho0 dx^dim divided by it.
double lattice_kernel_sum(const SimParams& p, double dx);

// The time-step limits of validation.md: min(cfl h / (c + v), 0.25 sqrt(h / g), 0.125 h^2 / nu).
double cfl_time_step(const SimParams& p, double v_max, double cfl);

}  // namespace sph
