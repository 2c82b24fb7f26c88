#include "studies/agreement.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"

namespace sph::studies {

std::vector<AgreementCase> default_agreement_cases() {
  std::vector<AgreementCase> cases;
  for (const auto& s : builtin_scenes()) {
    if (s.dimension == 2) cases.push_back({s.name, Preset::paper});
    cases.push_back({s.name, Preset::physical});
  }
  return cases;
}

AgreementPoint compare_to_reference(const SimConfig& config, const ParticleState& reference, const ParticleState& state) {
  AgreementPoint p;
  p.deviation = compare_states(config, state, reference);
  std::vector<double> e(std::min(state.size(), reference.size()));
  for (std::size_t i = 0; i < e.size(); ++i) {
    const double d = glm::length(state.position[i] - reference.position[i]) / config->h;
    e[i] = std::isfinite(d) ? d : std::numeric_limits<double>::infinity();
  }
  if (!e.empty()) {
    std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2), e.end());
    p.median_position_h = e[e.size() / 2];
  }
  const Metrics a = compute_metrics(config, state), b = compute_metrics(config, reference);
  p.kinetic_energy_rel = b.kinetic_energy > 0.0 ? std::abs(a.kinetic_energy - b.kinetic_energy) / b.kinetic_energy : 0.0;
  p.total_energy_rel = b.total_energy != 0.0 ? std::abs(a.total_energy - b.total_energy) / std::abs(b.total_energy) : 0.0;
  return p;
}

AgreementStudy run_agreement_study(const AgreementSettings& settings, BackendPool& pool, Progress& progress) {
  AgreementStudy study{settings, {}, {}};
  std::vector<std::int64_t> checkpoints = settings.checkpoints;
  std::sort(checkpoints.begin(), checkpoints.end());
  if (checkpoints.empty() || checkpoints.front() <= 0) throw InvalidInput("agreement checkpoints must be positive step counts");
  const std::vector<std::string> backends = start_backends(settings.backends, pool, progress, study.skipped);
  for (const auto& c : settings.cases) {
    const SceneSpec spec = load_scene(c.scene);
    if (c.preset == Preset::paper && spec.dimension != 2) continue;
    // The reference: the CPU backend in double precision, its neighbour search by cells above a
    // few thousand particles (the same sums in another order: differences at double rounding).
    const Scene reference_scene =
        build_scene(spec, c.preset, settings.particles, settings.extra, RunChoices{NeighborMode::automatic, {}});
    std::vector<ParticleState> reference;
    {
      SimulationRun ref(pool.get("cpu"), reference_scene, DetectorLimits{});
      for (const auto step : checkpoints) {
        ref.advance_to(step);
        // Kept even when the detector fires: the comparison is about agreement, and the state is
        // still the reference's.
        reference.push_back(ref.state());
        if (!ref.stable()) {
          // advance_to takes no further steps once unstable: run the reference on by hand.
          break;
        }
      }
      if (reference.size() < checkpoints.size()) {
        progress.line(cat("reference ", c.scene, "/", to_string(c.preset), " unstable: ", ref.verdict().message,
                          "; later checkpoints are left out"));
      }
    }
    for (const auto& name : backends)
      for (const auto& neighbour : settings.neighbours) {
        RunChoices choices;
        if (!neighbour.empty()) choices.neighbor = parse_neighbor_mode(neighbour);
        const Scene scene = build_scene(spec, c.preset, settings.particles, settings.extra, choices);
        SimulationRun run(pool.get(name), scene);
        const std::string active(to_string(run.backend().active_neighbor_mode()));
        for (std::size_t k = 0; k < reference.size(); ++k) {
          run.advance_to(checkpoints[k]);
          if (run.steps() != checkpoints[k]) break;  // stopped by the detector
          AgreementPoint p = compare_to_reference(scene.config, reference[k], run.state());
          p.backend = name;
          p.scene = c.scene;
          p.neighbour = active;
          p.preset = c.preset;
          p.particles = scene.config->particles;
          p.step = checkpoints[k];
          p.stable = run.stable();
          progress.line(cat(name, " ", c.scene, "/", to_string(c.preset), " ", active, " N = ", p.particles, " step ",
                            p.step, ": max ", p.deviation.max_position_h, " h, RMS ", p.deviation.rms_position_h,
                            " h, density ", p.deviation.max_density_rel, " rho0"));
          study.points.push_back(p);
        }
      }
  }
  return study;
}

nlohmann::json to_json(const AgreementStudy& study) {
  const AgreementSettings& s = study.settings;
  nlohmann::json cases = nlohmann::json::array();
  for (const auto& c : s.cases) cases.push_back({{"scene", c.scene}, {"preset", to_string(c.preset)}});
  nlohmann::json points = nlohmann::json::array();
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json("inf"); };
  for (const auto& p : study.points)
    points.push_back({{"backend", p.backend},
                      {"scene", p.scene},
                      {"preset", to_string(p.preset)},
                      {"neighbor", p.neighbour},
                      {"particles", p.particles},
                      {"step", p.step},
                      {"max_position_h", num(p.deviation.max_position_h)},
                      {"rms_position_h", num(p.deviation.rms_position_h)},
                      {"median_position_h", num(p.median_position_h)},
                      {"max_density_rel", num(p.deviation.max_density_rel)},
                      {"kinetic_energy_rel", num(p.kinetic_energy_rel)},
                      {"total_energy_rel", num(p.total_energy_rel)},
                      {"stable", p.stable}});
  return {{"study", "agreement"},
          {"schema", 1},
          {"settings",
           {{"backends", s.backends},
            {"cases", cases},
            {"particles", s.particles},
            {"checkpoints", s.checkpoints},
            {"neighbors", s.neighbours},
            {"extra_overrides", nlohmann::json(s.extra)}}},
          {"reference", "cpu backend (double precision), neighbour mode auto (cells above 4096 particles)"},
          {"skipped", study.skipped},
          {"points", points}};
}

}  // namespace sph::studies
