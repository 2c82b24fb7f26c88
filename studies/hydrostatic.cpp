#include "studies/hydrostatic.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"

namespace sph::studies {

namespace {

// Samples of the hold window averaged per particle: what is left of the slowest mode (the
// column breathing at period 4 H / c) averages out over whole periods.
constexpr int kHoldSamples = 8;

// Rest depth of the fluid: its volume at rest density over the box's footprint.
double rest_depth(const Scene& scene) {
  const SimParams& p = scene.config.params();
  double footprint = 1.0;
  for (int a = 0; a < p.dimension; ++a)
    if (a != 1) footprint *= p.box.max[a] - p.box.min[a];
  return static_cast<double>(p.particles) * (p.mass / p.rest_density) / footprint;
}

// The variant's overrides with the study's --set ones over them: every run of the study starts here.
Overrides study_overrides(const HydrostaticSettings& settings) {
  Overrides o = settings.variant.overrides;
  for (const auto& [k, v] : settings.extra) o[k] = v;
  return o;
}

// The column's breathing period 4H/c.
double breathing_period(const Scene& scene) { return 4.0 * rest_depth(scene) / std::sqrt(scene.config->stiffness); }

// The ringing run's gravity ramp in seconds, `periods` breathing periods; refused unless it ends
// before the ringing's window (it would be measured while the load still grows).
double ringing_ramp_seconds(const Scene& scene, double periods, double ringing_time) {
  const double ramp = periods * breathing_period(scene);
  if (!(ramp < ringing_time - kRingingWindow))
    throw InvalidInput(cat("--ringing-ramp-periods ", periods, " is a gravity ramp of ", ramp, " s for '", scene.name,
                           "'; it must end before the ringing's window, the last ", kRingingWindow,
                           " s of --ringing-time ", ringing_time, " s (fewer periods, a longer --ringing-time, or 0 for none)"));
  return ramp;
}

}  // namespace

void measure_hydrostatic(const Scene& scene, const ParticleState& s, HydrostaticResult& out) {
  const SimParams& p = scene.config.params();
  const double g = -p.gravity.y;
  if (!(g > 0.0) || glm::length(p.gravity) != g)
    throw InvalidInput("the hydrostatic study needs gravity along -y");
  const double H = rest_depth(scene);
  const double floor = p.box.min.y;
  const double scale = p.rest_density * g * H;
  out.depth = H;
  const auto rho = model_density(scene.config, s);
  double dev_sum = 0.0, err2 = 0.0;
  out.interior = 0;
  out.density_dev_max_pct = 0.0;
  out.max_speed = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double y = s.position[i].y - floor;
    const double exact = p.rest_density * g * std::max(0.0, H - y);
    err2 += (s.pressure[i] - exact) * (s.pressure[i] - exact);
    out.max_speed = std::max(out.max_speed, glm::length(s.velocity[i]));
    if (y > H - 2.0 * p.h) continue;
    const double dev = std::abs(rho[i] / p.rest_density - 1.0) * 100.0;
    dev_sum += dev;
    out.density_dev_max_pct = std::max(out.density_dev_max_pct, dev);
    ++out.interior;
  }
  out.density_dev_mean_pct = out.interior > 0 ? dev_sum / static_cast<double>(out.interior) : kNaN;
  out.profile_error = std::sqrt(err2 / static_cast<double>(s.size())) / scale;

  // Layers of height h from the floor to the surface: mean pressure against the exact value at
  // the layer's mean height, and a linear fit for the slope.
  const int layers = std::max(1, static_cast<int>(std::ceil(H / p.h)));
  std::vector<double> sum_p(static_cast<std::size_t>(layers), 0.0), sum_y(sum_p.size(), 0.0);
  std::vector<int> count(sum_p.size(), 0);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const int l = std::clamp(static_cast<int>((s.position[i].y - floor) / p.h), 0, layers - 1);
    sum_p[static_cast<std::size_t>(l)] += s.pressure[i];
    sum_y[static_cast<std::size_t>(l)] += s.position[i].y - floor;
    ++count[static_cast<std::size_t>(l)];
  }
  out.layer_y.clear();
  out.layer_pressure.clear();
  out.layer_exact.clear();
  double lerr2 = 0.0, sy = 0, sp = 0, syy = 0, syp = 0;
  for (std::size_t l = 0; l < sum_p.size(); ++l) {
    if (count[l] == 0) continue;
    const double y = sum_y[l] / count[l], pm = sum_p[l] / count[l];
    const double exact = p.rest_density * g * std::max(0.0, H - y);
    out.layer_y.push_back(y);
    out.layer_pressure.push_back(pm);
    out.layer_exact.push_back(exact);
    lerr2 += (pm - exact) * (pm - exact);
    // The fit leaves out the top layer, where the truncated kernel under-counts density.
    if (y < H - p.h) sy += y, sp += pm, syy += y * y, syp += y * pm;
  }
  const auto used = static_cast<double>(std::count_if(out.layer_y.begin(), out.layer_y.end(),
                                                      [&](double y) { return y < H - p.h; }));
  out.layer_profile_error = out.layer_y.empty() ? kNaN : std::sqrt(lerr2 / static_cast<double>(out.layer_y.size())) / scale;
  out.pressure_slope = used >= 2 ? -(used * syp - sy * sp) / (used * syy - sy * sy) / (p.rest_density * g) : kNaN;
}

HydrostaticResult run_hydrostatic(Backend& backend, const SceneSpec& spec, std::int64_t particles,
                                  const HydrostaticSettings& settings) {
  Overrides o = study_overrides(settings);
  const Scene scene = build_scene(spec, Preset::physical, particles, o);
  const SimParams& p = scene.config.params();
  HydrostaticResult r;
  r.scene = spec.name;
  r.dimension = p.dimension;
  r.particles = p.particles;
  r.spacing = scene.spacing;
  r.h = p.h;
  r.dt = p.dt;
  r.config = to_json(p);
  r.sound_speed = std::sqrt(p.stiffness);
  const double H = rest_depth(scene);
  r.depth = H;

  // Settling: the slowest mode (wave number pi / 2H) decays at nu k^2 under the raised
  // viscosity nu = rho0-free alpha h c / (2 (dim + 2)); four e-foldings unless a time is given.
  Overrides settle_o = o;
  settle_o["viscosity_alpha"] = settings.settle_alpha;
  const Scene settling = build_scene(spec, Preset::physical, particles, settle_o);
  const double nu = settings.settle_alpha * p.h * r.sound_speed / (2.0 * (p.dimension + 2));
  const double k = std::numbers::pi / (2.0 * H);
  r.settle_time = settings.settle_time > 0.0 ? settings.settle_time : kSlowestModeEfolds / (nu * k * k);
  const double period = 4.0 * H / r.sound_speed;
  r.hold_time = settings.hold_time > 0.0 ? settings.hold_time : 2.0 * period;

  BatchTiming total{0, 0.0, 0.0, 0.0, TimingSource::cpu};
  ParticleState settled;
  {
    SimulationRun run(backend, settling);
    run.advance_to(run.step_at(r.settle_time));
    accumulate(total, run.timing());
    r.verdict = run.verdict();
    settled = run.state();
  }
  if (r.verdict.stable) {
    Scene held = scene;
    held.initial = settled;
    SimulationRun run(backend, held);
    const std::int64_t end = run.step_at(r.hold_time);
    ParticleState mean = settled;
    std::fill(mean.position.begin(), mean.position.end(), glm::dvec3(0.0));
    std::fill(mean.velocity.begin(), mean.velocity.end(), glm::dvec3(0.0));
    std::fill(mean.pressure.begin(), mean.pressure.end(), 0.0);
    std::fill(mean.density.begin(), mean.density.end(), 0.0);
    for (int sample = 1; sample <= kHoldSamples && run.stable(); ++sample) {
      if (!run.advance_to(end * sample / kHoldSamples)) break;
      const ParticleState& s = run.state();
      for (std::size_t i = 0; i < s.size(); ++i) {
        mean.position[i] += s.position[i] / double{kHoldSamples};
        mean.velocity[i] += s.velocity[i] / double{kHoldSamples};
        mean.pressure[i] += s.pressure[i] / double{kHoldSamples};
        mean.density[i] += s.density[i] / double{kHoldSamples};
      }
    }
    accumulate(total, run.timing());
    r.verdict = run.verdict();
    if (r.verdict.stable) {
      measure_hydrostatic(scene, mean, r);
      // The speed left at the end, not the mean velocity (which averages the breathing out).
      r.max_speed = 0.0;
      for (const auto& v : run.state().velocity) r.max_speed = std::max(r.max_speed, glm::length(v));
    }
  }
  r.timing = {{"steps", total.steps},
              {"device_seconds", total.device_seconds},
              {"wall_seconds", total.wall_seconds},
              {"source", to_string(total.source)}};
  return r;
}

RingingResult run_ringing(Backend& backend, const SceneSpec& spec, std::int64_t particles,
                          const HydrostaticSettings& settings, double ramp_periods, bool damped) {
  RingingResult out;
  if (!(settings.ringing_time > 0.0)) return out;
  if (!(ramp_periods >= 0.0) || !std::isfinite(ramp_periods))
    throw InvalidInput(cat("the ringing run's gravity ramp must be 0 or a positive number of periods (got ", ramp_periods, ")"));
  if (damped && !(ramp_periods > 0.0))
    throw InvalidInput("the damped ringing run damps while the gravity ramp lasts; it needs a ramp (periods > 0)");
  Overrides o = study_overrides(settings);
  Scene scene = build_scene(spec, Preset::physical, particles, o);
  const double H = rest_depth(scene);
  const double period = breathing_period(scene);
  // The ramp in seconds from the column's own period (the ramp changes neither H nor c).
  o.erase("gravity_ramp");
  if (ramp_periods > 0.0) o["gravity_ramp"] = ringing_ramp_seconds(scene, ramp_periods, settings.ringing_time);
  scene = build_scene(spec, Preset::physical, particles, o);
  out.ramp_time = scene.config->gravity_ramp;
  out.ramp_periods = ramp_periods;
  // Damped: the ramp runs under the damping (its own scene, as the settling's), and `scene`
  // becomes what follows it, the configuration's own parameters under full gravity (the ramp
  // over; a new run's clock starts at 0), into which the state at the ramp's end is carried.
  std::optional<Scene> damping;
  if (damped) {
    const SimParams& q = scene.config.params();
    // The drag: every mode's amplitude decays as exp(-rate t / 2), kSlowestModeEfolds e-foldings
    // over the ramp's T at rate 2 kSlowestModeEfolds / T (far below the step's bound, rate dt < 1).
    const double rate = settings.ringing_damping_rate >= 0.0 ? settings.ringing_damping_rate
                                                             : 2.0 * kSlowestModeEfolds / out.ramp_time;
    // The alpha whose viscosity nu = alpha h c / (2 (dim + 2)) takes the slowest mode (k = pi / 2H)
    // down kSlowestModeEfolds e-foldings, nu k^2 T, over the ramp's T (as for the settling), at
    // most the explicit step's viscous bound dt <= 0.125 l^2 / nu (Morris, Fox & Zhu 1997), l the
    // smoothing length, half the kernels' support h: above it the scene's time step would not
    // resolve the viscous diffusion it adds.
    const double k = std::numbers::pi / (2.0 * H);
    const double c = std::sqrt(q.stiffness);
    const double efolds = kSlowestModeEfolds * 2.0 * (q.dimension + 2) / (q.h * c * k * k * out.ramp_time);
    const double l = 0.5 * q.h;
    const double stable = 2.0 * (q.dimension + 2) * (0.125 * l * l / q.dt) / (q.h * c);
    // The configuration's own alpha, from its viscosity mu = rho0 alpha h c / (2 (dim + 2)).
    const double own = q.viscosity * 2.0 * (q.dimension + 2) / (q.rest_density * q.h * c);
    const double alpha = settings.ringing_damping_alpha > 0.0 ? settings.ringing_damping_alpha
                         : settings.ringing_damping_alpha < 0.0 ? std::min(efolds, stable)
                                                                : own;
    Overrides d = o;
    if (settings.ringing_damping_alpha != 0.0) d["viscosity_alpha"] = alpha;
    if (rate > 0.0) d["velocity_damping"] = rate;
    damping = build_scene(spec, Preset::physical, particles, d);
    o["gravity_ramp"] = 0.0;
    scene = build_scene(spec, Preset::physical, particles, o);
    out.damped = true;
    out.damping_rate = damping->config->velocity_damping;
    out.damping_alpha = alpha;
  }
  const SimParams& p = scene.config.params();
  const double g = -p.gravity.y;
  if (!(g > 0.0) || glm::length(p.gravity) != g) throw InvalidInput("the hydrostatic study needs gravity along -y");
  const double interval = period / std::max(1, settings.ringing_samples_per_period);
  const double floor = p.box.min.y;
  out.run = true;
  auto run = std::make_unique<SimulationRun>(backend, damped ? *damping : scene);
  double offset = 0.0;  // s: the time at which the current run started (the ramp's end once released)
  bool releasing = damped;
  // The damping's end: the run to the ramp's end, its state carried into the configuration's own.
  auto release = [&] {
    releasing = false;
    if (!run->advance_to(run->step_at(out.ramp_time))) return false;
    Scene next = scene;
    next.initial = run->state();
    offset = run->time();
    run.reset();
    run = std::make_unique<SimulationRun>(backend, next);
    return run->stable();
  };
  auto sample = [&] {
    double sum = 0.0;
    int count = 0;
    for (std::size_t i = 0; i < run->state().size(); ++i)
      if (run->state().position[i].y < floor + scene.spacing) sum += run->state().pressure[i], ++count;
    out.t.push_back(offset + run->time());
    out.load.push_back(count > 0 ? sum / count / (p.rest_density * g * H) : kNaN);
  };
  sample();
  const auto samples = static_cast<int>(std::ceil(settings.ringing_time / interval));
  for (int k = 1; k <= samples; ++k) {
    const double t = std::min(settings.ringing_time, k * interval);
    if (releasing && t > out.ramp_time && !release()) break;
    if (!run->advance_to(run->step_at(t - offset))) break;
    sample();
  }
  out.verdict = run->verdict();
  if (out.verdict.stable) {
    HydrostaticResult end;
    measure_hydrostatic(scene, run->state(), end);
    out.end_layer_profile_error = end.layer_profile_error;
    out.end_density_dev_mean_pct = end.density_dev_mean_pct;
    out.end_density_dev_max_pct = end.density_dev_max_pct;
  } else {
    out.end_layer_profile_error = out.end_density_dev_mean_pct = out.end_density_dev_max_pct = kNaN;
  }
  auto half_range = [&](double lo, double hi, double* mean) {
    double a = std::numeric_limits<double>::infinity(), b = -a, sum = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < out.t.size(); ++i)
      if (out.t[i] >= lo && out.t[i] <= hi) a = std::min(a, out.load[i]), b = std::max(b, out.load[i]), sum += out.load[i], ++n;
    if (mean) *mean = n > 0 ? sum / n : kNaN;
    return n > 1 ? 0.5 * (b - a) : kNaN;
  };
  // The first sample (t = 0, before any step) is the unloaded lattice; the first period after it.
  out.first_amplitude = half_range(interval / 2, period + interval / 2, nullptr);
  out.amplitude = half_range(settings.ringing_time - kRingingWindow, settings.ringing_time, &out.mean);
  if (!out.verdict.stable) out.amplitude = kNaN;
  return out;
}

HydrostaticStudy run_hydrostatic_study(const HydrostaticSettings& settings, BackendPool& pool, Progress& progress) {
  if (settings.particles.empty()) throw InvalidInput("the hydrostatic study needs a particle count");
  HydrostaticStudy study{settings, {}};
  Backend& backend = pool.get(settings.backend);
  // The ringing runs' ramps checked before anything runs (run_ringing's rule), not after a settling.
  if (settings.ringing_time > 0.0 && settings.ringing_ramp_periods > 0.0)
    for (std::size_t i = 0; i < settings.scenes.size(); ++i) {
      const SceneSpec spec = load_scene(settings.scenes[i]);
      const std::int64_t n = settings.particles[std::min(i, settings.particles.size() - 1)];
      ringing_ramp_seconds(build_scene(spec, Preset::physical, n, study_overrides(settings)), settings.ringing_ramp_periods,
                           settings.ringing_time);
    }
  for (std::size_t i = 0; i < settings.scenes.size(); ++i) {
    const SceneSpec spec = load_scene(settings.scenes[i]);
    const std::int64_t n = settings.particles[std::min(i, settings.particles.size() - 1)];
    HydrostaticResult r = run_hydrostatic(backend, spec, n, settings);
    r.ringing = run_ringing(backend, spec, n, settings);
    if (settings.ringing_ramp_periods > 0.0) {
      r.ringing_ramped = run_ringing(backend, spec, n, settings, settings.ringing_ramp_periods);
      if (settings.ringing_damped)
        r.ringing_damped = run_ringing(backend, spec, n, settings, settings.ringing_ramp_periods, true);
    }
    progress.line(cat(settings.backend, " ", r.scene, " N = ", r.particles, ": density deviation mean ",
                      r.density_dev_mean_pct, " % (max ", r.density_dev_max_pct, " %), profile error ",
                      r.layer_profile_error * 100.0, " % of rho0 g H (per particle ", r.profile_error * 100.0,
                      " %), slope ", r.pressure_slope, r.verdict.stable ? "" : "; UNSTABLE: " + r.verdict.message,
                      r.ringing.run ? cat("; from p = 0: ringing ", r.ringing.amplitude * 100.0, " % of the weight after ",
                                          settings.ringing_time, " s (", r.ringing.first_amplitude * 100.0,
                                          " % in the first period)")
                                    : std::string(),
                      r.ringing_ramped.run ? cat("; under a gravity ramp of ", r.ringing_ramped.ramp_periods, " periods (",
                                                 r.ringing_ramped.ramp_time, " s): ringing ",
                                                 r.ringing_ramped.amplitude * 100.0, " % of the weight")
                                           : std::string(),
                      r.ringing_damped.run ? cat("; the same damped while it lasts (velocity_damping ",
                                                 r.ringing_damped.damping_rate, " /s, viscosity_alpha ",
                                                 r.ringing_damped.damping_alpha, "): ringing ",
                                                 r.ringing_damped.amplitude * 100.0, " % of the weight")
                                           : std::string()));
    study.results.push_back(std::move(r));
  }
  return study;
}

namespace {

nlohmann::json ringing_json(const RingingResult& r) {
  if (!r.run) return nullptr;
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json series = nlohmann::json::array();
  for (std::size_t i = 0; i < r.t.size(); ++i) series.push_back({r.t[i], num(r.load[i])});
  return {{"series_columns", {"t", "bottom-row pressure / (rho0 g H)"}},
          {"series", series},
          {"ramp_time", r.ramp_time},
          {"ramp_periods", r.ramp_periods},
          {"damping_rate", r.damped ? nlohmann::json(r.damping_rate) : nlohmann::json()},
          {"damping_alpha", r.damped ? nlohmann::json(r.damping_alpha) : nlohmann::json()},
          {"window", kRingingWindow},
          {"amplitude", num(r.amplitude)},
          {"mean", num(r.mean)},
          {"first_period_amplitude", num(r.first_amplitude)},
          {"goal", kRingingGoal},
          {"meets_goal", r.meets_goal()},
          {"end_layer_profile_error", num(r.end_layer_profile_error)},
          {"end_density_dev_mean_pct", num(r.end_density_dev_mean_pct)},
          {"end_density_dev_max_pct", num(r.end_density_dev_max_pct)},
          {"stability", sph::to_json(r.verdict)}};
}

}  // namespace

nlohmann::json to_json(const HydrostaticStudy& study) {
  const HydrostaticSettings& s = study.settings;
  nlohmann::json results = nlohmann::json::array();
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  for (const auto& r : study.results)
    results.push_back({{"scene", r.scene},
                       {"dimension", r.dimension},
                       {"particles", r.particles},
                       {"spacing", r.spacing},
                       {"h", r.h},
                       {"dt", r.dt},
                       {"depth", r.depth},
                       {"sound_speed", r.sound_speed},
                       {"settle_time", r.settle_time},
                       {"hold_time", r.hold_time},
                       {"config", r.config},
                       {"interior_particles", r.interior},
                       {"density_dev_mean_pct", num(r.density_dev_mean_pct)},
                       {"density_dev_max_pct", num(r.density_dev_max_pct)},
                       {"profile_error", num(r.profile_error)},
                       {"layer_profile_error", num(r.layer_profile_error)},
                       {"pressure_slope", num(r.pressure_slope)},
                       {"layers", {{"y", r.layer_y}, {"pressure", r.layer_pressure}, {"exact", r.layer_exact}}},
                       {"max_speed_end", r.max_speed},
                       {"meets_goals", r.meets_goals()},
                       {"stability", sph::to_json(r.verdict)},
                       {"timing", r.timing},
                       {"ringing", ringing_json(r.ringing)},
                       {"ringing_ramp", ringing_json(r.ringing_ramped)},
                       {"ringing_damped", ringing_json(r.ringing_damped)}});
  return {{"study", "hydrostatic"},
          {"schema", 1},
          {"settings",
           {{"backend", s.backend},
            {"scenes", s.scenes},
            {"particles", s.particles},
            {"variant", to_json(s.variant)},
            {"extra_overrides", nlohmann::json(s.extra)},
            {"settle_alpha", s.settle_alpha},
            {"settle_time", s.settle_time},
            {"hold_time", s.hold_time},
            {"hold_samples", kHoldSamples},
            {"ringing_time", s.ringing_time},
            {"ringing_samples_per_period", s.ringing_samples_per_period},
            {"ringing_ramp_periods", s.ringing_ramp_periods},
            {"ringing_damped", s.ringing_damped},
            {"ringing_damping_rate", s.ringing_damping_rate >= 0.0 ? nlohmann::json(s.ringing_damping_rate)
                                                                    : nlohmann::json("e-foldings")},
            {"ringing_damping_alpha", s.ringing_damping_alpha > 0.0    ? nlohmann::json(s.ringing_damping_alpha)
                                      : s.ringing_damping_alpha < 0.0 ? nlohmann::json("e-foldings")
                                                                      : nlohmann::json("own")}}},
          {"goals",
           {{"density_dev_mean_pct", "< 1 (interior: more than 2 h below the surface)"},
            {"layer_profile_error", "< 0.05 (RMS over layers h thick of (p - rho0 g (H - y)) / (rho0 g H))"},
            {"ringing", "from p = 0: half the peak-to-peak of the bottom row's pressure over the last 0.1 s of "
                        "ringing_time (1 s) < 0.05 rho0 g H"},
            {"ringing_ramp", "the same under a gravity ramp of ringing_ramp_periods periods 4H/c"},
            {"ringing_damped", "the same ramp damped while it lasts, by a velocity damping (damping_rate: "
                               "ringing_damping_rate, or every mode's four e-foldings over the ramp) and the "
                               "viscosity_alpha damping_alpha, the configuration's own parameters after it (a start "
                               "procedure)"}}},
          {"results", results}};
}

}  // namespace sph::studies
