#include "studies/dam_break.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"
#include "core/reference_solver.hpp"

namespace sph::studies {

std::vector<ExperimentPoint> front_points(const ExperimentSeries& series) {
  std::vector<ExperimentPoint> points;
  for (std::size_t i = 0; i < series.T.size(); ++i) points.push_back({series.T[i], series.value[i]});
  return points;
}

const std::vector<ExperimentPoint>& martin_moyce_experiment() {
  static const std::vector<ExperimentPoint> points = front_points(martin_moyce_series());
  return points;
}

std::string_view to_string(FrontDefinition d) {
  return d == FrontDefinition::neighbors ? "neighbors" : "percentile";
}

double front_position(const SimConfig& config, const ParticleState& state, FrontDefinition def) {
  if (def == FrontDefinition::neighbors) return surge_front(config, state, 2);
  std::vector<double> x;
  x.reserve(state.size());
  for (const auto& p : state.position)
    if (std::isfinite(p.x)) x.push_back(p.x - config->box.min.x);
  if (x.empty()) return 0.0;
  // The 99.5th percentile by the nearest-rank rule: at least 0.5 % of the particles lie beyond.
  const auto rank = static_cast<std::size_t>(std::floor(0.995 * static_cast<double>(x.size() - 1)));
  std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(rank), x.end());
  return x[rank];
}

FrontError front_error(const std::vector<FrontSample>& curve, FrontDefinition def, double T_max, double delay) {
  return front_error(curve, def, martin_moyce_experiment(), T_max, delay);
}

FrontError front_error(const std::vector<FrontSample>& curve, FrontDefinition def,
                       const std::vector<ExperimentPoint>& experiment, double T_max, double delay) {
  FrontError e;
  double sum2 = 0.0, sum = 0.0;
  for (const auto& point : experiment) {
    if (point.T > T_max) break;
    const double T = point.T - delay;
    // The samples around the point (curve is in increasing T).
    std::size_t k = 1;
    while (k < curve.size() && curve[k].T < T) ++k;
    if (k >= curve.size() || curve[k - 1].T > T) continue;
    const FrontSample& lo = curve[k - 1];
    const FrontSample& hi = curve[k];
    const double w = hi.T > lo.T ? (T - lo.T) / (hi.T - lo.T) : 0.0;
    const double z = lo.Z(def) + w * (hi.Z(def) - lo.Z(def));
    const double rel = (z - point.Z) / point.Z;
    e.T.push_back(point.T);
    e.experiment.push_back(point.Z);
    e.simulation.push_back(z);
    e.relative.push_back(rel);
    sum2 += rel * rel;
    sum += rel;
    ++e.points;
  }
  if (e.points > 0) {
    e.rms = std::sqrt(sum2 / e.points);
    e.mean = sum / e.points;
  } else {
    e.rms = e.mean = kNaN;  // nothing compared (the run ended before the first point)
  }
  e.rms_after_delay = e.rms;
  if (delay == 0.0 && e.points > 0) {
    for (int d = 1; d <= 100; ++d) {
      const FrontError shifted = front_error(curve, def, experiment, T_max, 0.01 * d);
      if (shifted.points == e.points && shifted.rms < e.rms_after_delay) {
        e.rms_after_delay = shifted.rms;
        e.best_delay_T = 0.01 * d;
      }
    }
  }
  return e;
}

double tank_length_for(const SceneSpec& spec, const DamBreakSettings& settings) {
  const double a = column_width(spec);
  const double own = (spec.box.max.x - spec.box.min.x) / a;
  if (settings.tank_length > 0.0) return settings.tank_length;
  double z_max = 0.0;
  for (const double z : settings.experiment.value) z_max = std::max(z_max, z);
  return std::max(own, std::ceil(1.1 * z_max));
}

SceneSpec with_tank_length(SceneSpec spec, double length_in_a) {
  const double a = column_width(spec);
  const double x_max = spec.box.min.x + length_in_a * a;
  for (const auto& b : spec.blocks)
    if (b.max.x > x_max) throw InvalidInput(cat("a tank ", length_in_a, " a long is shorter than the scene's blocks"));
  for (const auto& q : spec.particles)
    if (q.position.x > x_max) throw InvalidInput(cat("a tank ", length_in_a, " a long is shorter than the scene's particles"));
  spec.box.max.x = x_max;
  return spec;
}

nlohmann::json to_json(const EnergyBudget& b) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& e : b.samples)
    rows.push_back({e.T, e.kinetic, e.potential, e.internal, e.total, e.work_viscous, e.work_diffusion, e.work_imbalance,
                    e.work_gravity_ramp, e.work_damping});
  nlohmann::json j = {{"columns", {"T", "kinetic", "potential", "internal", "total", "work_viscous", "work_diffusion",
                                   "work_imbalance", "work_gravity_ramp", "work_damping"}},
                      {"samples", rows},
                      {"initial", b.initial},
                      {"max_rise_rel", b.max_rise},
                      {"T_max_rise", b.T_max_rise},
                      {"with_rates", b.with_rates}};
  if (!b.samples.empty() && b.initial != 0.0) {
    // The budget at the last sample, in units of the initial energy: where it went.
    const EnergySample& e = b.samples.back();
    const double e0 = b.initial;
    nlohmann::json end = {{"T", e.T},
                          {"kinetic", e.kinetic / e0},
                          {"potential", e.potential / e0},
                          {"internal", e.internal / e0},
                          {"total", e.total / e0}};
    if (b.with_rates) {
      end["dissipated_viscous"] = -e.work_viscous / e0;
      end["dissipated_diffusion"] = -e.work_diffusion / e0;
      end["lost_discretisation_imbalance"] = -e.work_imbalance / e0;
      end["withheld_gravity_ramp"] = -e.work_gravity_ramp / e0;
      end["dissipated_damping"] = -e.work_damping / e0;
      end["lost_walls_time_stepping_residual"] =
          -(e.total - e0 - e.work_viscous - e.work_diffusion - e.work_imbalance - e.work_gravity_ramp - e.work_damping) /
          e0;
    }
    j["at_end_over_initial"] = end;
  }
  return j;
}

double column_width(const SceneSpec& spec) {
  if (spec.blocks.empty()) throw InvalidInput(cat("scene '", spec.name, "' has no block to serve as the column"));
  const double a = spec.blocks.front().max.x - spec.blocks.front().min.x;
  if (!(a > 0.0)) throw InvalidInput(cat("scene '", spec.name, "': the column (first block) has no width"));
  return a;
}

DamBreakRun run_dam_break(Backend& backend, const SceneSpec& spec, std::int64_t particles, const Variant& variant,
                          const Overrides& extra, const RunChoices& choices, double T_end, double T_sample, std::int64_t capture_step,
                          ParticleState* captured, const DamBreakSampling& sampling) {
  if (spec.dimension != 2) throw InvalidInput(cat("the dam-break study is 2D; scene '", spec.name, "' is 3D"));
  if (!(T_sample > 0.0) || !(T_end > 0.0)) throw InvalidInput("the dam-break study needs T_end > 0 and T_sample > 0");
  Overrides o = variant.overrides;
  for (const auto& [k, v] : extra) o[k] = v;
  const Scene scene = build_scene(spec, Preset::physical, particles, o, choices);
  const SimParams& p = scene.config.params();
  const double g = glm::length(p.gravity);
  if (!(g > 0.0)) throw InvalidInput("the dam-break study needs gravity (T = t sqrt(2 g / a))");

  DamBreakRun run;
  run.variant = variant;
  run.particles = p.particles;
  run.spacing = scene.spacing;
  run.h = p.h;
  run.dt = p.dt;
  run.a = column_width(spec);
  run.config = to_json(p);
  // The wall the column stands against is box.min.x; the block must touch it for Z to be
  // measured from the wall (the built-in scene's lattice is centred in the block, dx/2 from it).
  const double t_scale = std::sqrt(2.0 * g / run.a);

  SimulationRun sim(backend, scene);
  if (!sampling.series_dir.empty()) sim.keep_series(sampling.series_dir, sim.step_at(sampling.series_every / t_scale));
  run.energy.with_rates = sampling.energy && sampling.energy_rates;
  auto sample = [&] {
    const double T = sim.time() * t_scale;
    run.curve.push_back({T, front_position(scene.config, sim.state(), FrontDefinition::neighbors) / run.a,
                         front_position(scene.config, sim.state(), FrontDefinition::percentile) / run.a});
    if (!sampling.energy) return;
    const Metrics m = sim.metrics() ? *sim.metrics() : compute_metrics(scene.config, sim.state());
    EnergySample e{T, m.kinetic_energy, m.potential_energy, m.internal_energy, m.total_energy};
    if (run.energy.with_rates) {
      // At the run's own clock (the gravity ramp's factor is that of sim.steps()).
      ReferenceSolver reference(scene.config, sim.state(), sim.steps());
      const ReferenceSolver::EnergyRates r = reference.energy_rates();
      e.viscous_power = r.viscous;
      e.diffusion_power = r.diffusion;
      e.imbalance_power = r.pressure + r.internal;
      e.ramp_power = r.gravity_ramp;
      e.damping_power = r.damping;
      if (!run.energy.samples.empty()) {
        // Trapezoidal rule over the interval since the last sample, in seconds.
        const EnergySample& last = run.energy.samples.back();
        const double dt = (T - last.T) / t_scale;
        e.work_viscous = last.work_viscous + 0.5 * dt * (last.viscous_power + e.viscous_power);
        e.work_diffusion = last.work_diffusion + 0.5 * dt * (last.diffusion_power + e.diffusion_power);
        e.work_imbalance = last.work_imbalance + 0.5 * dt * (last.imbalance_power + e.imbalance_power);
        e.work_gravity_ramp = last.work_gravity_ramp + 0.5 * dt * (last.ramp_power + e.ramp_power);
        e.work_damping = last.work_damping + 0.5 * dt * (last.damping_power + e.damping_power);
      }
    }
    if (run.energy.samples.empty()) run.energy.initial = e.total;
    const double rise = run.energy.initial != 0.0 ? (e.total - run.energy.initial) / std::abs(run.energy.initial) : 0.0;
    if (rise > run.energy.max_rise || run.energy.samples.empty()) {
      run.energy.max_rise = rise;
      run.energy.T_max_rise = T;
    }
    run.energy.samples.push_back(e);
  };
  sample();
  bool capture_pending = captured != nullptr && capture_step >= 0;
  for (int k = 1;; ++k) {
    const double T = std::min(T_end, k * T_sample);
    const std::int64_t step = sim.step_at(T / t_scale);
    if (capture_pending && capture_step <= step) {
      if (!sim.advance_to(capture_step)) break;
      *captured = sim.state();
      capture_pending = false;
    }
    if (!sim.advance_to(step)) break;
    sample();
    if (T >= T_end) break;
  }
  const std::vector<ExperimentPoint> experiment =
      sampling.experiment ? front_points(*sampling.experiment) : martin_moyce_experiment();
  run.error_neighbors = front_error(run.curve, FrontDefinition::neighbors, experiment, kMartinMoyceErrorTmax);
  run.error_percentile = front_error(run.curve, FrontDefinition::percentile, experiment, kMartinMoyceErrorTmax);
  run.error_all_neighbors = front_error(run.curve, FrontDefinition::neighbors, experiment, T_end);
  run.error_all_percentile = front_error(run.curve, FrontDefinition::percentile, experiment, T_end);
  run.verdict = sim.verdict();
  run.timing = sim.timing_json();
  run.simulated_per_device_second = sim.simulated_per_device_second();
  return run;
}

DamBreakStudy run_dam_break_study(const DamBreakSettings& settings, BackendPool& pool, Progress& progress,
                                  const std::function<void(const DamBreakStudy&)>& keep) {
  DamBreakStudy study{settings, {}};
  if (settings.experiment.quantity() != "surge_front")
    throw InvalidInput(cat("experiment ", settings.experiment.origin, " is a '", settings.experiment.quantity(),
                           "' series; the dam-break study compares 'surge_front'"));
  const SceneSpec scene_spec = load_scene(settings.scene);
  const SceneSpec spec = with_tank_length(scene_spec, tank_length_for(scene_spec, settings));
  Backend& backend = pool.get(settings.backend);
  DamBreakSampling sampling;
  sampling.experiment = &settings.experiment;
  sampling.energy = true;
  sampling.energy_rates = settings.energy_budget;
  sampling.series_every = settings.series_every;
  for (const auto n : settings.particles)
    for (const auto& variant : settings.variants) {
      if (!settings.series_dir.empty())
        sampling.series_dir = (std::filesystem::path(settings.series_dir) / cat(variant.label, "_n", n)).string();
      DamBreakRun run = run_dam_break(backend, spec, n, variant, settings.extra, {}, settings.T_end, settings.T_sample, -1,
                                      nullptr, sampling);
      progress.line(cat(settings.backend, " ", variant.label, " N = ", run.particles, ": front error RMS ",
                        run.error_neighbors.rms * 100.0, " % (neighbours), ", run.error_percentile.rms * 100.0,
                        " % (99.5th percentile); energy at most ", run.energy.max_rise * 100.0, " % above its start",
                        run.verdict.stable ? "" : "; UNSTABLE: " + run.verdict.message));
      study.runs.push_back(std::move(run));
      if (keep) keep(study);
    }
  study.complete = true;
  return study;
}

namespace {

nlohmann::json to_json(const FrontError& e) {
  return {{"rms", e.rms},
          {"mean", e.mean},
          {"points", e.points},
          {"T", e.T},
          {"experiment", e.experiment},
          {"simulation", e.simulation},
          {"relative", e.relative},
          {"diagnostic_best_delay_T", e.best_delay_T},
          {"diagnostic_rms_after_delay", e.rms_after_delay}};
}

// The tank of the runs, in column widths (from the first run's box).
double tank_length_a(const DamBreakStudy& study) {
  const DamBreakRun& r = study.runs.front();
  const auto& box = r.config.at("box");
  return (box.at("max")[0].get<double>() - box.at("min")[0].get<double>()) / r.a;
}

}  // namespace

nlohmann::json to_json(const DamBreakStudy& study) {
  const DamBreakSettings& s = study.settings;
  nlohmann::json variants = nlohmann::json::array();
  for (const auto& v : s.variants) variants.push_back(to_json(v));
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& r : study.runs) {
    nlohmann::json curve = nlohmann::json::array();
    for (const auto& c : r.curve) curve.push_back({c.T, c.Z_neighbors, c.Z_percentile});
    runs.push_back({{"variant", r.variant.label},
                    {"particles", r.particles},
                    {"spacing", r.spacing},
                    {"h", r.h},
                    {"dt", r.dt},
                    {"a", r.a},
                    {"config", r.config},
                    {"curve_columns", {"T", "Z_neighbors", "Z_percentile"}},
                    {"curve", curve},
                    {"error", {{"neighbors", to_json(r.error_neighbors)}, {"percentile", to_json(r.error_percentile)}}},
                    {"error_all_points",
                     {{"T_max", s.T_end},
                      {"neighbors", to_json(r.error_all_neighbors)},
                      {"percentile", to_json(r.error_all_percentile)}}},
                    {"energy", to_json(r.energy)},
                    {"stability", sph::to_json(r.verdict)},
                    {"timing", r.timing}});
  }
  // Per variant and front definition: the errors by resolution and whether they fall as N grows.
  nlohmann::json summary = nlohmann::json::array();
  for (const auto& v : s.variants)
    for (const FrontDefinition def : kFrontDefinitions) {
      std::vector<std::pair<std::int64_t, double>> by_n;
      for (const auto& r : study.runs)
        if (r.variant.label == v.label) by_n.emplace_back(r.particles, r.verdict.stable ? r.error(def).rms : kNaN);
      std::sort(by_n.begin(), by_n.end());
      bool improving = by_n.size() >= 2;
      for (std::size_t i = 1; i < by_n.size(); ++i)
        improving = improving && std::isfinite(by_n[i].second) && by_n[i].second <= by_n[i - 1].second;
      nlohmann::json rms = nlohmann::json::array();
      for (const auto& [n, e] : by_n) rms.push_back({{"particles", n}, {"rms", std::isfinite(e) ? nlohmann::json(e) : nlohmann::json()}});
      const double finest = by_n.empty() ? kNaN : by_n.back().second;
      // Convergence: the error against the experiment, and the curve's own change between
      // successive resolutions (RMS of Z_coarse - Z_fine over the common samples, in a), which
      // falls to zero as the discretisation converges whatever the model's error.
      std::vector<const DamBreakRun*> ordered;
      for (const auto& r : study.runs)
        if (r.variant.label == v.label) ordered.push_back(&r);
      std::sort(ordered.begin(), ordered.end(), [](auto* a, auto* b) { return a->spacing > b->spacing; });
      std::vector<ConvergencePoint> error_points, self_points;
      for (std::size_t k = 0; k < ordered.size(); ++k) {
        error_points.push_back({ordered[k]->spacing / ordered[k]->a, ordered[k]->verdict.stable ? ordered[k]->error(def).rms : kNaN});
        if (k == 0) continue;
        const auto& a = ordered[k - 1]->curve;
        const auto& b = ordered[k]->curve;
        double d2 = 0.0;
        std::size_t n = std::min(a.size(), b.size());
        for (std::size_t i = 0; i < n; ++i) d2 += (a[i].Z(def) - b[i].Z(def)) * (a[i].Z(def) - b[i].Z(def));
        const bool both = ordered[k - 1]->verdict.stable && ordered[k]->verdict.stable && n > 0;
        self_points.push_back({ordered[k]->spacing / ordered[k]->a, both ? std::sqrt(d2 / static_cast<double>(n)) : kNaN});
      }
      summary.push_back({{"variant", v.label},
                         {"front", to_string(def)},
                         {"rms_by_particles", rms},
                         {"convergence_error", convergence_json(error_points)},
                         {"convergence_self_difference", convergence_json(self_points)},
                         {"finest_rms", std::isfinite(finest) ? nlohmann::json(finest) : nlohmann::json()},
                         {"improving_with_resolution", improving},
                         {"meets_goal", std::isfinite(finest) && finest <= 0.05 && improving}});
    }
  return {{"study", "dam_break"},
          {"schema", 1},
          {"complete", study.complete},
          {"settings",
           {{"backend", s.backend},
            {"scene", s.scene},
            {"particles", s.particles},
            {"variants", variants},
            {"extra_overrides", nlohmann::json(s.extra)},
            {"T_end", s.T_end},
            {"T_sample", s.T_sample},
            {"tank_length_a", study.runs.empty() ? nlohmann::json() : nlohmann::json(tank_length_a(study))},
            {"energy_budget", s.energy_budget},
            {"error_T_max", kMartinMoyceErrorTmax}}},
          {"goal", "RMS relative front error <= 5% over the experimental points with T <= 3.5, falling with resolution"},
          {"experiment", to_json(s.experiment)},
          {"runs", runs},
          {"summary", summary}};
}

}  // namespace sph::studies
