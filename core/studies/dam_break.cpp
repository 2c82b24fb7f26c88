#include "core/studies/dam_break.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"

namespace sph::studies {

const std::vector<ExperimentPoint>& martin_moyce_experiment() {
  static const std::vector<ExperimentPoint> points = {
      {0.832, 1.217}, {1.219, 1.474}, {1.997, 2.292}, {2.547, 2.995},  {3.345, 4.134},
      {4.034, 4.944}, {4.418, 5.881}, {5.091, 6.980}, {5.685, 7.945},  {6.306, 8.966},
      {6.822, 9.986}, {7.439, 10.963}, {8.031, 11.977}, {8.633, 13.005}, {9.237, 13.970}};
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
  FrontError e;
  double sum2 = 0.0, sum = 0.0;
  for (const auto& point : martin_moyce_experiment()) {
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
      const FrontError shifted = front_error(curve, def, T_max, 0.01 * d);
      if (shifted.points == e.points && shifted.rms < e.rms_after_delay) {
        e.rms_after_delay = shifted.rms;
        e.best_delay_T = 0.01 * d;
      }
    }
  }
  return e;
}

double column_width(const SceneSpec& spec) {
  if (spec.blocks.empty()) throw InvalidInput(cat("scene '", spec.name, "' has no block to serve as the column"));
  const double a = spec.blocks.front().max.x - spec.blocks.front().min.x;
  if (!(a > 0.0)) throw InvalidInput(cat("scene '", spec.name, "': the column (first block) has no width"));
  return a;
}

DamBreakRun run_dam_break(Backend& backend, const SceneSpec& spec, std::int64_t particles, const Variant& variant,
                          const Overrides& extra, double T_end, double T_sample, std::int64_t capture_step,
                          ParticleState* captured) {
  if (spec.dimension != 2) throw InvalidInput(cat("the dam-break study is 2D; scene '", spec.name, "' is 3D"));
  if (!(T_sample > 0.0) || !(T_end > 0.0)) throw InvalidInput("the dam-break study needs T_end > 0 and T_sample > 0");
  Overrides o = variant.overrides;
  for (const auto& [k, v] : extra) o[k] = v;
  const Scene scene = build_scene(spec, Preset::physical, particles, o);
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
  auto sample = [&] {
    run.curve.push_back({sim.time() * t_scale,
                         front_position(scene.config, sim.state(), FrontDefinition::neighbors) / run.a,
                         front_position(scene.config, sim.state(), FrontDefinition::percentile) / run.a});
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
  run.error_neighbors = front_error(run.curve, FrontDefinition::neighbors);
  run.error_percentile = front_error(run.curve, FrontDefinition::percentile);
  run.verdict = sim.verdict();
  run.timing = sim.timing_json();
  run.simulated_per_device_second = sim.simulated_per_device_second();
  return run;
}

DamBreakStudy run_dam_break_study(const DamBreakSettings& settings, BackendPool& pool, Progress& progress) {
  DamBreakStudy study{settings, {}};
  const SceneSpec spec = load_scene(settings.scene);
  Backend& backend = pool.get(settings.backend);
  for (const auto& variant : settings.variants)
    for (const auto n : settings.particles) {
      DamBreakRun run = run_dam_break(backend, spec, n, variant, settings.extra, settings.T_end, settings.T_sample);
      progress.line(cat(settings.backend, " ", variant.label, " N = ", run.particles, ": front error RMS ",
                        run.error_neighbors.rms * 100.0, " % (neighbours), ", run.error_percentile.rms * 100.0,
                        " % (99.5th percentile)", run.verdict.stable ? "" : "; UNSTABLE: " + run.verdict.message));
      study.runs.push_back(std::move(run));
    }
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

}  // namespace

nlohmann::json to_json(const DamBreakStudy& study) {
  const DamBreakSettings& s = study.settings;
  nlohmann::json experiment = nlohmann::json::array();
  for (const auto& p : martin_moyce_experiment()) experiment.push_back({p.T, p.Z});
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
      summary.push_back({{"variant", v.label},
                         {"front", to_string(def)},
                         {"rms_by_particles", rms},
                         {"finest_rms", std::isfinite(finest) ? nlohmann::json(finest) : nlohmann::json()},
                         {"improving_with_resolution", improving},
                         {"meets_goal", std::isfinite(finest) && finest <= 0.05 && improving}});
    }
  return {{"study", "dam_break"},
          {"schema", 1},
          {"settings",
           {{"backend", s.backend},
            {"scene", s.scene},
            {"particles", s.particles},
            {"variants", variants},
            {"extra_overrides", nlohmann::json(s.extra)},
            {"T_end", s.T_end},
            {"T_sample", s.T_sample},
            {"error_T_max", kMartinMoyceErrorTmax}}},
          {"goal", "RMS relative front error <= 5% over the experimental points with T <= 3.5, falling with resolution"},
          {"experiment", {{"source", "Martin & Moyce (1952), Fig. 3, a = 2.25 in"}, {"columns", {"T", "Z/a"}}, {"points", experiment}}},
          {"runs", runs},
          {"summary", summary}};
}

}  // namespace sph::studies
