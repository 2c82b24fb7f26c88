#include "studies/cost.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"
#include "core/profiled_backend.hpp"

namespace sph::studies {

namespace {

// The dt at this CFL number, shortened so that T_agreement falls exactly on a step: every run is
// compared with the reference at the same simulated time.
double exact_dt(const SceneSpec& spec, std::int64_t n, const Overrides& o, double cfl, double t_agree) {
  Overrides with = o;
  with["cfl"] = cfl;
  const Scene probe = build_scene(spec, Preset::physical, n, with);
  const double steps = std::ceil(t_agree / probe.config->dt - 1e-9);
  return t_agree / steps;
}

}  // namespace

void mark_pareto(std::vector<CostPoint>& points, double CostPoint::*error, bool CostPoint::*flag) {
  for (auto& p : points) {
    p.*flag = false;
    if (!p.verdict.stable || !std::isfinite(p.*error)) continue;
    bool dominated = false;
    for (const auto& q : points) {
      if (&q == &p || !q.verdict.stable || !std::isfinite(q.*error)) continue;
      const bool no_worse = q.simulated_per_second >= p.simulated_per_second && q.*error <= p.*error;
      const bool better = q.simulated_per_second > p.simulated_per_second || q.*error < p.*error;
      if (no_worse && better) {
        dominated = true;
        break;
      }
    }
    p.*flag = !dominated;
  }
}

namespace {
// The study with its Pareto marks (after every point for `after_point`, and at the end).
CostStudy marked(CostStudy study) {
  mark_pareto(study.points, &CostPoint::front_error, &CostPoint::pareto_front);
  mark_pareto(study.points, &CostPoint::agreement_rms_h, &CostPoint::pareto_agreement);
  return study;
}
}  // namespace

CostStudy run_cost_study(const CostSettings& settings, BackendPool& pool, Progress& progress,
                         const std::function<void(const CostStudy&)>& after_point) {
  CostStudy study{settings, {}, {}};
  const SceneSpec spec = load_scene(settings.scene);
  const double a = column_width(spec);
  std::vector<double> cfls = settings.cfls;
  std::sort(cfls.begin(), cfls.end());
  if (cfls.empty() || !(cfls.front() > 0.0)) throw InvalidInput("the cost study needs positive CFL numbers");
  Overrides base = settings.variant.overrides;
  for (const auto& [k, v] : settings.extra) base[k] = v;
  const std::int64_t default_n = settings.default_particles > 0 ? settings.default_particles : spec.default_particles;

  // Simulated time of the agreement comparison: T_agreement in the dam break's units.
  const Scene probe = build_scene(spec, Preset::physical, settings.particles.front(), base);
  const double t_scale = std::sqrt(2.0 * glm::length(probe.config->gravity) / a);
  const double t_agree = settings.T_agreement / t_scale;

  const std::vector<std::string> backends = start_backends(settings.backends, pool, progress, study.skipped);

  for (const auto n : settings.particles) {
    // The reference trajectory at this resolution.
    Overrides ro = base;
    ro["dt"] = exact_dt(spec, n, base, settings.reference_cfl, t_agree);
    const Scene ref_scene = build_scene(spec, Preset::physical, n, ro, RunChoices{NeighborMode::automatic, {}});
    ParticleState reference;
    {
      SimulationRun ref(pool.get("cpu"), ref_scene);
      ref.advance_to(ref.step_at(t_agree));
      if (!ref.stable()) throw Error(cat("the cost study's reference (CFL ", settings.reference_cfl, ", N = ", n,
                                         ") blew up: ", ref.verdict().message));
      reference = ref.state();
    }
    auto run_point = [&](const std::string& name, const std::string& neighbour, double cfl) {
      Overrides o = base;
      const double dt = exact_dt(spec, n, base, cfl, t_agree);
      o["dt"] = dt;
      const std::int64_t agree_step = std::llround(t_agree / dt);
      ParticleState captured;
      const DamBreakRun run = run_dam_break(pool.get(name), spec, n, Variant{settings.variant.label, o}, {},
                                            RunChoices{parse_neighbor_mode(neighbour), {}}, settings.T_end, settings.T_sample, agree_step, &captured);
      CostPoint p;
      p.backend = name;
      p.neighbour = neighbour;
      p.neighbour_active = to_string(pool.get(name).active_neighbor_mode());
      p.particles = run.particles;
      p.cfl = cfl;
      p.dt = dt;
      p.steps = run.timing.value("steps", std::int64_t{0});
      p.device_seconds = run.timing.value("device_seconds", 0.0);
      p.simulated_per_second = run.simulated_per_device_second;
      p.timing_source = run.timing.value("source", "");
      p.verdict = run.verdict;
      if (run.verdict.stable) {
        p.front_error = run.error_neighbors.rms;
        p.front_error_percentile = run.error_percentile.rms;
      }
      if (captured.size() == reference.size()) {
        const StateDeviation d = compare_states(ref_scene.config, captured, reference);
        p.agreement_rms_h = d.rms_position_h;
        p.agreement_max_h = d.max_position_h;
      }
      if (auto* profiled = dynamic_cast<ProfiledBackend*>(&pool.get(name)))
        p.passes = sph::to_json(profiled->take_profile());
      p.is_default = std::abs(cfl - settings.default_cfl) < 1e-12 && n == default_n &&
                     neighbour == settings.default_neighbour;
      progress.line(cat(name, " ", neighbour, " N = ", p.particles, " CFL ", cfl, ": ", p.simulated_per_second,
                        " simulated s per device s, front error ", p.front_error * 100.0, " %, agreement ",
                        p.agreement_rms_h, " h", p.is_default ? " (the default)" : "",
                        p.verdict.stable ? "" : "; UNSTABLE: " + p.verdict.message));
      study.points.push_back(p);
      if (after_point) after_point(marked(study));
      return run.verdict.stable;
    };
    const bool default_swept = std::find(settings.neighbours.begin(), settings.neighbours.end(),
                                         settings.default_neighbour) != settings.neighbours.end() &&
                               std::any_of(cfls.begin(), cfls.end(), [&](double c) {
                                 return std::abs(c - settings.default_cfl) < 1e-12;
                               });
    for (const auto& name : backends) {
      for (const auto& neighbour : settings.neighbours)
        for (const double cfl : cfls)
          if (!run_point(name, neighbour, cfl)) break;  // larger CFL numbers only get worse
      // The default configuration is marked on the plot even when the sweep leaves it out (e.g.
      // the preset's brute force on a GPU, where brute_tiled sums the same pairs faster).
      if (n == default_n && !default_swept) run_point(name, settings.default_neighbour, settings.default_cfl);
    }
  }
  study.complete = true;
  return marked(std::move(study));
}

nlohmann::json to_json(const CostStudy& study) {
  const CostSettings& s = study.settings;
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json points = nlohmann::json::array();
  for (const auto& p : study.points)
    points.push_back({{"backend", p.backend},
                      {"neighbor", p.neighbour},
                      {"neighbor_active", p.neighbour_active},
                      {"particles", p.particles},
                      {"cfl", p.cfl},
                      {"dt", p.dt},
                      {"steps", p.steps},
                      {"device_seconds", p.device_seconds},
                      {"simulated_per_second", p.simulated_per_second},
                      {"timing_source", p.timing_source},
                      {"stability", sph::to_json(p.verdict)},
                      {"front_error", num(p.front_error)},
                      {"front_error_percentile", num(p.front_error_percentile)},
                      {"agreement_rms_h", num(p.agreement_rms_h)},
                      {"agreement_max_h", num(p.agreement_max_h)},
                      {"default", p.is_default},
                      {"pareto_front_error", p.pareto_front},
                      {"pareto_agreement", p.pareto_agreement},
                      {"passes", p.passes}});
  return {{"study", "cost"},
          {"schema", 1},
          {"settings",
           {{"backends", s.backends},
            {"neighbors", s.neighbours},
            {"particles", s.particles},
            {"cfls", s.cfls},
            {"scene", s.scene},
            {"variant", to_json(s.variant)},
            {"extra_overrides", nlohmann::json(s.extra)},
            {"T_end", s.T_end},
            {"T_sample", s.T_sample},
            {"T_agreement", s.T_agreement},
            {"reference_cfl", s.reference_cfl},
            {"default", {{"cfl", s.default_cfl}, {"neighbor", s.default_neighbour}, {"particles", s.default_particles}}}}},
          {"skipped", study.skipped},
          {"complete", study.complete},
          {"points", points}};
}

}  // namespace sph::studies
