#include "studies/stability.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/stepping.hpp"
#include "core/io.hpp"

namespace sph::studies {

namespace {

std::string default_scene(Preset p) { return p == Preset::paper ? "dam_break" : "martin_moyce"; }

double max_speed(const ParticleState& s) {
  double v = 0.0;
  for (const auto& u : s.velocity) v = std::max(v, glm::length(u));
  return v;
}

// v_max as the presets derive it: free fall over the fluid's height (standard gravity when the
// scene has none), or the largest initial speed.
double preset_v_max(const Scene& scene) {
  const double g = glm::length(scene.config->gravity);
  double v = std::sqrt(2.0 * (g > 0.0 ? g : 9.80665) * scene.fluid_height);
  for (const auto& u : scene.initial.velocity) v = std::max(v, glm::length(u));
  return v;
}

nlohmann::json to_json(const StabilityCell& c) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  return {{"dt_factor", c.dt_factor},
          {"stiffness_factor", c.stiffness_factor},
          {"dt", c.dt},
          {"stiffness", c.stiffness},
          {"cfl_number", c.cfl_number},
          {"steps", c.steps},
          {"stable", c.verdict.stable},
          {"reason", to_string(c.verdict.reason)},
          {"failure_step", c.verdict.step},
          {"failure_time", num(c.failure_time)},
          {"message", c.verdict.message},
          {"max_step_move_h", c.max_step_move_h},
          {"max_speed", c.max_speed}};
}

}  // namespace

bool all_finite(const ParticleState& s) {
  auto ok = [](const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); };
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!ok(s.position[i]) || !ok(s.velocity[i])) return false;
    if (i < s.density.size() && !std::isfinite(s.density[i])) return false;
    if (i < s.pressure.size() && !std::isfinite(s.pressure[i])) return false;
  }
  return true;
}

StabilityCell run_stability_cell(Backend& backend, const SceneSpec& spec, const StabilityMapSettings& settings,
                                 double dt_factor, double stiffness_factor) {
  const Scene base = build_scene(spec, settings.preset, settings.particles, settings.extra);
  Overrides o = settings.extra;
  o["dt"] = base.config->dt * dt_factor;
  o["stiffness"] = base.config->stiffness * stiffness_factor;
  const Scene scene = build_scene(spec, settings.preset, settings.particles, o);
  StabilityCell c;
  c.dt_factor = dt_factor;
  c.stiffness_factor = stiffness_factor;
  c.dt = scene.config->dt;
  c.stiffness = scene.config->stiffness;
  c.cfl_number = c.dt * (std::sqrt(c.stiffness) + preset_v_max(scene)) / scene.config->h;
  const auto total = std::max<std::int64_t>(
      1, std::llround(static_cast<double>(settings.base_steps) / dt_factor));
  const std::int64_t every = std::max<std::int64_t>(1, total / std::max(1, settings.checks));
  SimulationRun run(backend, scene);
  for (std::int64_t s = every; run.stable(); s += every) {
    run.advance_to(std::min(s, total));
    c.max_speed = std::max(c.max_speed, max_speed(run.state()));
    if (run.steps() >= total) break;
  }
  c.steps = run.steps();
  c.max_step_move_h = c.max_speed * c.dt / scene.config->h;
  c.verdict = run.verdict();
  if (!c.verdict.stable) c.failure_time = static_cast<double>(c.verdict.step) * c.dt;
  return c;
}

StabilityMap run_stability_map(const StabilityMapSettings& settings, BackendPool& pool, Progress& progress) {
  StabilityMap map;
  map.settings = settings;
  map.scene = settings.scene.empty() ? default_scene(settings.preset) : settings.scene;
  const SceneSpec spec = load_scene(map.scene);
  const Scene base = build_scene(spec, settings.preset, settings.particles, settings.extra);
  map.base_dt = base.config->dt;
  map.base_stiffness = base.config->stiffness;
  map.v_max = preset_v_max(base);
  map.h = base.config->h;
  Backend& backend = pool.get(settings.backend);
  auto report = [&](const StabilityCell& c) {
    progress.line(cat(settings.backend, " ", to_string(settings.preset), " ", map.scene, " dt x", c.dt_factor,
                      " k x", c.stiffness_factor, " (CFL ", c.cfl_number, "): ",
                      c.verdict.stable ? "stable" : cat("unstable at step ", c.verdict.step, " (",
                                                        to_string(c.verdict.reason), ")")));
  };
  for (const double fdt : settings.dt_factors)
    for (const double fk : settings.stiffness_factors) {
      map.cells.push_back(run_stability_cell(backend, spec, settings, fdt, fk));
      report(map.cells.back());
    }
  // Bisection of the largest stable dt at the preset's stiffness, between the largest stable
  // factor of the map and the next larger (unstable) one.
  double lo = kNaN, hi = kNaN;
  for (const auto& c : map.cells) {
    if (c.stiffness_factor != 1.0) continue;
    if (c.verdict.stable && !(c.dt_factor <= lo)) lo = c.dt_factor;
  }
  for (const auto& c : map.cells)
    if (c.stiffness_factor == 1.0 && !c.verdict.stable && c.dt_factor > lo && !(c.dt_factor >= hi)) hi = c.dt_factor;
  if (std::isfinite(lo) && std::isfinite(hi)) {
    for (int b = 0; b < settings.bisections; ++b) {
      const double mid = std::sqrt(lo * hi);
      map.refine.push_back(run_stability_cell(backend, spec, settings, mid, 1.0));
      report(map.refine.back());
      (map.refine.back().verdict.stable ? lo : hi) = mid;
    }
  }
  map.largest_stable_dt_factor = lo;
  map.smallest_unstable_dt_factor = hi;
  if (std::isfinite(lo))
    map.largest_stable_cfl = lo * map.base_dt * (std::sqrt(map.base_stiffness) + map.v_max) / map.h;
  return map;
}

nlohmann::json to_json(const StabilityMap& map) {
  const StabilityMapSettings& s = map.settings;
  nlohmann::json cells = nlohmann::json::array(), refine = nlohmann::json::array();
  for (const auto& c : map.cells) cells.push_back(to_json(c));
  for (const auto& c : map.refine) refine.push_back(to_json(c));
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  return {{"preset", to_string(s.preset)},
          {"scene", map.scene},
          {"backend", s.backend},
          {"particles", s.particles},
          {"base_steps", s.base_steps},
          {"checks", s.checks},
          {"dt_factors", s.dt_factors},
          {"stiffness_factors", s.stiffness_factors},
          {"extra_overrides", nlohmann::json(s.extra)},
          {"base_dt", map.base_dt},
          {"base_stiffness", map.base_stiffness},
          {"v_max", map.v_max},
          {"h", map.h},
          {"base_cfl_number", map.base_dt * (std::sqrt(map.base_stiffness) + map.v_max) / map.h},
          {"cells", cells},
          {"refine", refine},
          {"largest_stable_dt_factor", num(map.largest_stable_dt_factor)},
          {"smallest_unstable_dt_factor", num(map.smallest_unstable_dt_factor)},
          {"largest_stable_cfl", num(map.largest_stable_cfl)}};
}

// ---- stress cases -------------------------------------------------------------------------

namespace {

LatticeBlock block(glm::dvec3 lo, glm::dvec3 hi) {
  LatticeBlock b;
  b.min = lo;
  b.max = hi;
  return b;
}

ExplicitParticle particle(double x, double y, double vx = 0.0, double vy = 0.0) {
  ExplicitParticle p;
  p.position = {x, y, 0.0};
  p.velocity = {vx, vy, 0.0};
  return p;
}

// A 2D box [-1, 1]^2 with a resting block on the floor at spacing 1/16 (exact in binary, so an
// explicit particle can sit exactly on a lattice site): 16 x 8 particles from (-0.5, -1).
SceneSpec resting_block(const std::string& name) {
  SceneSpec s;
  s.name = name;
  s.dimension = 2;
  s.box = {{-1, -1, 0}, {1, 1, 0}};
  s.spacing = 0.0625;
  s.blocks = {block({-0.5, -1, 0}, {0.5, -0.5, 0})};
  return s;
}

std::int64_t lattice_count(const SceneSpec& s) {
  std::int64_t n = 0;
  for (const auto& b : s.blocks) {
    std::int64_t c = 1;
    for (int a = 0; a < s.dimension; ++a)
      c *= std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor((b.max[a] - b.min[a]) / *s.spacing + 1e-9)));
    n += c;
  }
  return n + static_cast<std::int64_t>(s.particles.size());
}

}  // namespace

std::vector<StressCase> stress_cases(std::int64_t long_steps, std::int64_t long_particles) {
  std::vector<StressCase> cases;
  auto add = [&](StressCase c) {
    if (!c.particles && !c.spec.blocks.empty()) c.particles = lattice_count(c.spec);
    cases.push_back(std::move(c));
  };
  for (const Preset preset : {Preset::physical, Preset::paper}) {
    const std::string suffix = preset == Preset::paper ? "_paper" : "";
    // Under mirror walls (physical) the block's floor row sits half a spacing above the floor
    // (build_scene): the lattice site (0, -0.75) of the paper's layout is (0, -0.71875) there.
    const double row = preset == Preset::paper ? 0.0 : 0.03125;
    {
      StressCase c;
      c.name = "coincident_pair" + suffix;
      c.description = "a resting block with a second particle exactly on one lattice site";
      c.spec = resting_block(c.name);
      c.spec.particles = {particle(0.0, -0.75 + row)};
      c.preset = preset;
      c.expectation = preset == Preset::paper
                          ? "finite and stable: zero pair pressure force at r = 0, the pair moves as one"
                          : "finite: zero pair pressure force at r = 0; the doubled site is +33 % density, "
                            "flagged by the density band at step 0";
      add(c);
    }
    {
      StressCase c;
      c.name = "coincident_cluster" + suffix;
      c.description = "64 particles at one lattice site inside the block and 64 at one point in the air";
      c.spec = resting_block(c.name);
      for (int k = 0; k < 64; ++k) c.spec.particles.push_back(particle(0.0, -0.75 + row));
      for (int k = 0; k < 64; ++k) c.spec.particles.push_back(particle(0.5, 0.5));
      c.preset = preset;
      c.expectation = preset == Preset::paper ? "finite (the paper preset has no density band)"
                                              : "finite; the clusters' density flagged at step 0";
      add(c);
    }
    {
      StressCase c;
      c.name = "walls_and_corners" + suffix;
      c.description = "particles exactly on every wall, 8 coincident in each corner, all moving into the walls";
      c.spec = resting_block(c.name);
      for (const double x : {-1.0, 1.0})
        for (const double y : {-1.0, 1.0})
          for (int k = 0; k < 8; ++k) c.spec.particles.push_back(particle(x, y, 2.0 * x, 2.0 * y));
      for (int k = -7; k <= 7; ++k) {
        const double t = k / 8.0;
        c.spec.particles.push_back(particle(-1.0, t, -1.0, 0.0));
        c.spec.particles.push_back(particle(1.0, t, 1.0, 0.0));
        c.spec.particles.push_back(particle(t, 1.0, 0.0, 1.0));
      }
      c.preset = preset;
      c.expectation = preset == Preset::paper
                          ? "finite; nothing leaves the box (one-wall rule: within 2 h)"
                          : "finite; nothing leaves the box; the corners' density flagged at step 0";
      add(c);
    }
    {
      StressCase c;
      c.name = "dense_overlap" + suffix;
      c.description = "a second lattice offset by dx/2 overlapping the left half of the block: twice the density there";
      c.spec = resting_block(c.name);
      c.spec.blocks.push_back(block({-0.5 + 0.03125, -1 + 0.03125 + row, 0}, {-0.03125, -0.5 - 0.03125 + row, 0}));
      c.preset = preset;
      c.expectation = preset == Preset::paper ? "finite; the overlap expands"
                                              : "finite; the overlap expands (density flagged at step 0)";
      add(c);
    }
    {
      StressCase c;
      c.name = "zero_gravity" + suffix;
      c.description = "the resting block with gravity 0";
      c.spec = resting_block(c.name);
      c.overrides["gravity"] = 0.0;
      c.preset = preset;
      c.expectation = preset == Preset::physical ? "stable: the block stays nearly at rest"
                                                 : "stable: the paper's always-positive pressure spreads the block";
      add(c);
    }
  }
  {
    StressCase c;
    c.name = "high_viscosity";
    c.description = "the resting block with 1000x the artificial viscosity (alpha 50); dt from the viscous limit";
    c.spec = resting_block(c.name);
    c.overrides["viscosity_alpha"] = 50.0;
    c.expectation = "stable: dt <= 0.125 h^2 / nu keeps the explicit viscosity stable";
    add(c);
  }
  {
    StressCase c;
    c.name = "high_viscosity_fixed_dt";
    c.description = "alpha 50 at the dt of alpha 0.05 (3.6x above the viscous limit)";
    c.spec = resting_block(c.name);
    c.overrides["viscosity_alpha"] = 50.0;
    c.overrides["dt"] = build_scene(resting_block("probe"), Preset::physical, lattice_count(resting_block("probe")))
                            .config->dt;
    c.expectation = "unstable: the explicit viscosity overshoots; the detector must say so";
    add(c);
  }
  {
    StressCase c;
    c.name = "high_viscosity_paper";
    c.description = "the paper dam break (N = 500) with 100x its viscosity at its own dt";
    c.spec = find_builtin_scene("dam_break");
    c.preset = Preset::paper;
    c.particles = 500;
    c.overrides["viscosity"] = 300000.0;
    // The explicit viscous rate mu m lap W / rho^2 goes as mu dx^-2 at the paper's scaling: at
    // N = 500 (dx 4.5x the paper's) 100x the viscosity is 5x the rate of the paper's own
    // N = 20000, where dt is already about half the limit.
    c.expectation = "unstable: dt is about 2.5x the explicit viscous limit";
    add(c);
  }
  {
    StressCase c;
    c.name = "long_run_paper";
    c.description = cat("the paper dam break (N = ", long_particles, ") for many steps, grid neighbours");
    c.spec = find_builtin_scene("dam_break");
    c.preset = Preset::paper;
    c.particles = long_particles;
    c.choices.neighbor = NeighborMode::grid;  // the paper's arithmetic, found faster
    c.steps = long_steps;
    c.check_every = std::max<std::int64_t>(10, long_steps / 100);
    c.expectation = "stable: the paper's gas settles into a layer and stays";
    add(c);
  }
  return cases;
}

StressResult run_stress_case(Backend& backend, const std::string& backend_name, const StressCase& c) {
  const Scene scene = build_scene(c.spec, c.preset, c.particles, c.overrides, c.choices);
  StressResult r;
  r.name = c.name;
  r.backend = backend_name;
  r.description = c.description;
  r.expectation = c.expectation;
  r.preset = c.preset;
  r.particles = scene.config->particles;
  backend.load(scene.config, scene.initial);
  BlowUpDetector detector(scene.config);
  detector.check(0, scene.initial);
  ParticleState s = scene.initial;
  run_steps(backend, c.steps, c.check_every, [&](std::int64_t done) {
    s = backend.read_state();
    if (!all_finite(s) && r.finite) {
      r.finite = false;
      r.first_non_finite = done;
    }
    detector.check(done, s);
    r.max_speed = std::max(r.max_speed, max_speed(s));
    r.steps = done;
    return r.finite;  // nothing more to learn from NaN
  });
  r.max_step_move_h = r.max_speed * scene.config->dt / scene.config->h;
  r.verdict = detector.verdict();
  r.density_min = s.density.empty() ? 0.0 : *std::min_element(s.density.begin(), s.density.end());
  r.density_max = s.density.empty() ? 0.0 : *std::max_element(s.density.begin(), s.density.end());
  return r;
}

StressStudy run_stress_study(const std::vector<std::string>& backends, const std::vector<StressCase>& cases,
                             BackendPool& pool, Progress& progress) {
  StressStudy study;
  study.backends = start_backends(backends, pool, progress, study.skipped);
  for (const auto& c : cases)
    for (const auto& name : study.backends) {
      StressResult r = run_stress_case(pool.get(name), name, c);
      progress.line(cat(name, " ", c.name, " (N = ", r.particles, ", ", r.steps, " steps): ",
                        r.finite ? "finite" : cat("NON-FINITE at step ", r.first_non_finite), ", ",
                        r.verdict.stable ? "stable" : "detector: " + r.verdict.message));
      study.results.push_back(std::move(r));
    }
  return study;
}

nlohmann::json to_json(const StressStudy& study) {
  nlohmann::json results = nlohmann::json::array();
  for (const auto& r : study.results)
    results.push_back({{"case", r.name},
                       {"backend", r.backend},
                       {"description", r.description},
                       {"expectation", r.expectation},
                       {"preset", to_string(r.preset)},
                       {"particles", r.particles},
                       {"steps", r.steps},
                       {"finite", r.finite},
                       {"first_non_finite_step", r.first_non_finite},
                       {"stability", sph::to_json(r.verdict)},
                       {"max_speed", r.max_speed},
                       {"max_step_move_h", r.max_step_move_h},
                       {"density_min", r.density_min},
                       {"density_max", r.density_max}});
  return {{"backends", study.backends}, {"skipped", study.skipped}, {"results", results}};
}

}  // namespace sph::studies
