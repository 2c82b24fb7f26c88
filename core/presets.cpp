#include "core/presets.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/json_input.hpp"

namespace sph {

namespace {

constexpr double kStandardGravity = 9.80665;

std::optional<double> number(const Overrides& o, std::string_view key) {
  auto it = o.find(key);
  if (it == o.end()) return std::nullopt;
  if (!it->second.is_number())
    throw InvalidInput(cat("override '", key, "' must be a number (got ", json_excerpt(it->second), ")"));
  double v = it->second.get<double>();
  if (!std::isfinite(v)) throw InvalidInput(cat("override '", key, "' must be finite"));
  return v;
}

std::optional<std::string> name(const Overrides& o, std::string_view key) {
  auto it = o.find(key);
  if (it == o.end()) return std::nullopt;
  if (!it->second.is_string())
    throw InvalidInput(cat("override '", key, "' must be a name (got ", json_excerpt(it->second), ")"));
  return it->second.get<std::string>();
}

std::optional<glm::dvec3> gravity_override(const Overrides& o, int dimension) {
  auto it = o.find("gravity");
  if (it == o.end()) return std::nullopt;
  const auto& j = it->second;
  // Checked here: a non-finite gravity would otherwise surface as a non-finite dt (it sets v_max).
  auto component = [&](const nlohmann::json& c) {
    if (!c.is_number() || !std::isfinite(c.get<double>()))
      throw InvalidInput(cat("override 'gravity' must hold finite numbers (got ", json_excerpt(j), ")"));
    return c.get<double>();
  };
  if (j.is_number()) return glm::dvec3(0.0, -component(j), 0.0);  // magnitude, downwards
  if (!j.is_array() || static_cast<int>(j.size()) != dimension)
    throw InvalidInput(cat("override 'gravity' must be a number (downwards) or ", dimension,
                           " numbers (got ", json_excerpt(j), ")"));
  glm::dvec3 g(0.0);
  for (int a = 0; a < dimension; ++a) g[a] = component(j[static_cast<std::size_t>(a)]);
  return g;
}

}  // namespace

std::optional<bool> boolean_override(const Overrides& o, std::string_view key) {
  auto it = o.find(key);
  if (it == o.end()) return std::nullopt;
  if (!it->second.is_boolean())
    throw InvalidInput(cat("override '", key, "' must be true or false (got ", json_excerpt(it->second), ")"));
  return it->second.get<bool>();
}

WallModel wall_model_for(Preset preset, const Overrides& o) {
  if (auto v = name(o, "wall_model")) return parse_wall_model(*v);
  return preset == Preset::paper ? WallModel::paper_one_wall : WallModel::mirror_no_slip;
}

double cfl_time_step(const SimParams& p, double v_max, double cfl) {
  const double c = std::sqrt(p.stiffness);
  double dt = std::numeric_limits<double>::infinity();
  if (c + v_max > 0.0) dt = cfl * p.h / (c + v_max);
  const double g = glm::length(p.gravity);
  if (g > 0.0) dt = std::min(dt, 0.25 * std::sqrt(p.h / g));
  const double nu = p.viscosity / p.rest_density;
  if (nu > 0.0) dt = std::min(dt, 0.125 * p.h * p.h / nu);
  return dt;
}

double lattice_kernel_sum(const SimParams& p, double dx) {
  const KernelConstants k = kernel_constants(p);
  const double h2 = p.h * p.h;
  const auto reach = static_cast<int>(std::floor(p.h / dx));
  const int rz = p.dimension == 3 ? reach : 0;
  double sum = 0.0;
  for (int i = -reach; i <= reach; ++i)
    for (int j = -reach; j <= reach; ++j)
      for (int l = -rz; l <= rz; ++l) {
        const double r2 = dx * dx * static_cast<double>(i * i + j * j + l * l);
        if (r2 < h2) sum += k.poly6 * (h2 - r2) * (h2 - r2) * (h2 - r2);
      }
  return sum * std::pow(dx, p.dimension);
}

SimParams make_params(Preset preset, const PresetInputs& in, const Overrides& o,
                      DerivedQuantities* derived) {
  SimParams p;
  p.dimension = in.dimension;
  p.particles = in.particles;
  p.box = in.box;
  const double dx = in.spacing;
  const double h_factor = number(o, "h_factor").value_or(2.0);
  p.h = number(o, "h").value_or(h_factor * dx);

  double cfl = 0.25;
  if (preset == Preset::paper) {
    if (in.dimension != 2)
      throw InvalidInput("the paper preset is 2D; use --preset physical for 3D scenes");
    // The paper's constants at its spacing of 0.01 (N = 20000); at other counts the lattice is
    // geometrically similar and mass scales with dx^3 because the paper's kernels carry 3D
    // normalisation (a 2D lattice's density goes as m / dx^3): the density ratio, pressure and
    // so the dynamics stay those of the paper's scene.
    p.rest_density = 1000.0;
    p.mass = 0.02 * std::pow(dx / 0.01, 3);
    p.stiffness = 2000.0;
    p.viscosity = 3000.0;
    p.gravity = {0.0, -9806.65, 0.0};
    // The paper's dt at its spacing and coarser. Finer lattices need a smaller one: the explicit
    // viscosity term's rate, mu m lap W / rho^2 with m ~ dx^3 and lap W ~ dx^-5, grows as dx^-2,
    // and at the paper's own spacing dt times that rate is already about 1.1 of the limit 2 in
    // the bulk (more at the free surface, where rho is lower). With dt = 1e-4 the run blows up
    // at N = 60000 within 50 steps; dt ~ dx^2 keeps the paper's margin (tests/core_scenes_test).
    p.dt = 1e-4 * std::min(1.0, (dx / 0.01) * (dx / 0.01));
    p.wall_damping = 0.3;
    p.clamp_pressure = true;
    p.kernels = KernelNormalization::mueller_3d;
  } else {
    p.rest_density = 1000.0;
    p.gravity = {0.0, -9.81, 0.0};
    // Mirror walls (no slip), the symmetric pressure force and the Wendland gradient: a resting
    // column then carries rho0 g (H - y) within the validation goal (studies/README.md);
    // with the paper's form, spiky gradient and clamped walls it carried about 2.5 times that.
    // No slip because the dam-break front then approaches Martin & Moyce's as the resolution
    // grows (RMS 13.0 % at N = 400 to 1.8 % at 20000, 99.5th-percentile front), while under free
    // slip it runs further ahead the finer the lattice (2.3 % to 5.9 %): the experiment's
    // front is slowed by the floor, and the inviscid limit outruns it.
    p.wall_damping = 0.0;
    p.clamp_pressure = true;
    p.kernels = KernelNormalization::dimension;
    p.pressure_form = PressureForm::symmetric;
    p.pressure_kernel = PressureKernel::wendland;
  }

  // Overrides of the base values.
  if (auto v = number(o, "rest_density")) p.rest_density = *v;
  if (auto g = gravity_override(o, in.dimension)) p.gravity = *g;
  p.wall_model = wall_model_for(preset, o);
  if (auto v = number(o, "wall_damping")) p.wall_damping = *v;
  if (auto v = boolean_override(o, "clamp_pressure")) p.clamp_pressure = *v;
  if (auto v = name(o, "kernels")) p.kernels = parse_kernel_normalization(*v);
  if (auto v = name(o, "pressure_form")) p.pressure_form = parse_pressure_form(*v);
  if (auto v = name(o, "pressure_kernel")) p.pressure_kernel = parse_pressure_kernel(*v);
  if (auto v = name(o, "neighbor")) p.neighbor_mode = parse_neighbor_mode(*v);
  if (auto v = number(o, "workgroup_size")) {
    if (*v < 0 || *v != std::floor(*v) || *v > 65536)
      throw InvalidInput(cat("work-group size must be a positive integer (got ", *v, ")"));
    p.workgroup_size = static_cast<std::uint32_t>(*v);
  }
  if (auto v = boolean_override(o, "deterministic")) p.deterministic = *v;
  if (auto v = number(o, "tile_split")) {
    if (*v < 0 || *v != std::floor(*v) || *v > 64)
      throw InvalidInput(cat("tile_split must be 0 (automatic) or a power of two up to 64 (got ", *v, ")"));
    p.tile_split = static_cast<std::uint32_t>(*v);
  }
  if (auto v = number(o, "cfl")) cfl = *v;
  if (auto v = number(o, "gate_speed")) p.gate_speed = *v;
  if (auto v = number(o, "gate_x")) p.gate_x = *v;
  // delta-SPH acts on the continuity equation: a delta alone selects the continuity density; an
  // explicit density=summation with it is refused by SimConfig.
  if (auto v = number(o, "delta")) p.delta = *v;
  if (p.delta > 0.0) p.density_model = DensityModel::continuity;
  if (auto v = name(o, "density")) p.density_model = parse_density_model(*v);

  // Derived values.
  const double g = glm::length(p.gravity);
  // Without gravity, v_max still needs a scale: standard gravity over the same height.
  double v_max = std::sqrt(2.0 * (g > 0.0 ? g : kStandardGravity) * in.fluid_height);
  v_max = std::max(v_max, in.max_initial_speed);
  if (preset == Preset::physical) {
    // The lattice at rest density: its density sum is rho0 exactly. With m = rho0 dx^dim it
    // would be rho0 times the lattice's kernel sum (1.0146 in 2D, 1.0098 in 3D at h = 2 dx), a
    // fluid compressed from the start to a pressure of 0.0146 c_s^2 rho0 = 2.9 rho0 g H: the
    // dam break's column burst outwards at release and its front ran ahead (studies/README).
    p.mass = p.rest_density * std::pow(dx, in.dimension) / lattice_kernel_sum(p, dx);
    const double c = number(o, "sound_speed_factor").value_or(10.0) * v_max;
    p.stiffness = c * c;
  }
  if (auto v = number(o, "mass")) p.mass = *v;
  if (auto v = number(o, "stiffness")) p.stiffness = *v;
  if (preset == Preset::physical) {
    // Artificial viscosity in the Monaghan sense: nu = alpha h c / (2 (dim + 2)).
    const double alpha = number(o, "viscosity_alpha").value_or(0.05);
    p.viscosity = p.rest_density * alpha * p.h * std::sqrt(p.stiffness) / (2.0 * (in.dimension + 2));
  }
  if (auto v = number(o, "viscosity")) p.viscosity = *v;
  const double cfl_dt = cfl_time_step(p, v_max, cfl);
  if (preset == Preset::physical || o.contains("cfl")) p.dt = cfl_dt;
  if (auto v = number(o, "dt")) p.dt = *v;

  if (derived) *derived = {v_max, std::sqrt(p.stiffness), cfl_dt};
  return p;
}

}  // namespace sph
