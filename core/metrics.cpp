#include "core/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>

#include "core/boundary_particles.hpp"
#include "core/cell_list.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "core/mirror_walls.hpp"
#include "core/parallel.hpp"

namespace sph {

namespace {

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Positions with non-finite values replaced, so the grid can still be built.
std::vector<glm::dvec3> sanitized_positions(const ParticleState& s) {
  std::vector<glm::dvec3> p = s.position;
  for (auto& x : p)
    if (!finite(x)) x = glm::dvec3(std::numeric_limits<double>::max());
  return p;
}

template <class F>
void for_each_neighbor_pair(const SimConfig& c, const ParticleState& s, F&& f) {
  CellList grid(c->box, c->dimension, c->h, c->particles);
  const auto pos = sanitized_positions(s);
  grid.build(pos);
  const double h2 = c->h * c->h;
  const auto n = static_cast<std::int64_t>(pos.size());
#pragma omp parallel for schedule(static) if (n >= kMinParallelParticles)
  for (std::int64_t ii = 0; ii < n; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    grid.for_each_candidate(pos[i], [&](std::size_t j) {
      const glm::dvec3 d = pos[i] - pos[j];
      const double r2 = glm::dot(d, d);
      if (r2 < h2) f(i, j, r2);
    });
  }
}

double eos_energy(const SimParams& p, double rho) {
  if (!(rho > 0.0)) return 0.0;
  if (p.clamp_pressure && rho < p.rest_density) return 0.0;
  return p.stiffness * (std::log(rho / p.rest_density) + p.rest_density / rho - 1.0);
}

}  // namespace

namespace {

// The summation density and, when `count` is given, every particle's neighbour count within h
// (itself excluded), from one neighbour search: the blow-up detector needs both at every check,
// and at 1.6e7 particles each search costs seconds of host time between timed regions.
std::vector<double> summation_density(const SimConfig& c, const ParticleState& s, std::vector<int>* count) {
  std::vector<double> rho(s.size(), 0.0);
  if (count) count->assign(s.size(), 0);
  const KernelConstants k = kernel_constants(c.params());
  const double h2 = c->h * c->h;
  for_each_neighbor_pair(c, s, [&](std::size_t i, std::size_t j, double r2) {
    const double w = h2 - r2;
    rho[i] += c->mass * k.poly6 * w * w * w;
    if (count && i != j) ++(*count)[i];
  });
  if (is_mirror(c->wall_model)) {
    // The mirror walls' images belong to the configuration's density sum too.
    CellList grid(c->box, c->dimension, c->h, c->particles);
    const auto pos = sanitized_positions(s);
    grid.build(pos);
    const auto n = static_cast<std::int64_t>(pos.size());
#pragma omp parallel for schedule(static) if (n >= kMinParallelParticles)
    for (std::int64_t ii = 0; ii < n; ++ii) {
      const auto i = static_cast<std::size_t>(ii);
      const MirrorWalls walls = mirror_walls(c.params(), pos[i]);
      if (walls.count == 0) continue;
      grid.for_each_candidate(pos[i], [&](std::size_t j) {
        for_each_mirror_image(walls, pos[j], [&](const glm::dvec3& x, const glm::dvec3&, const glm::dvec3&) {
          const glm::dvec3 d = pos[i] - x;
          const double r2 = glm::dot(d, d);
          if (r2 < h2) rho[i] += c->mass * k.poly6 * (h2 - r2) * (h2 - r2) * (h2 - r2);
        });
      });
    }
  }
  if (is_boundary_particles(c->wall_model)) {
    // So do the boundary particles (the reference solver's own lattice).
    const BoundaryLattice b = boundary_lattice(c.params());
    CellList grid(b.box, c->dimension, c->h, static_cast<std::int64_t>(b.position.size()));
    grid.build(b.position);
    const auto pos = sanitized_positions(s);
    const auto n = static_cast<std::int64_t>(pos.size());
#pragma omp parallel for schedule(static) if (n >= kMinParallelParticles)
    for (std::int64_t ii = 0; ii < n; ++ii) {
      const auto i = static_cast<std::size_t>(ii);
      grid.for_each_candidate(pos[i], [&](std::size_t w) {
        const glm::dvec3 d = pos[i] - b.position[w];
        const double r2 = glm::dot(d, d);
        if (r2 < h2) rho[i] += b.mass * k.poly6 * (h2 - r2) * (h2 - r2) * (h2 - r2);
      });
    }
  }
  return rho;
}

// What the metrics and the detector read of a state's neighbourhoods, from one search.
struct NeighbourSums {
  std::vector<double> density;  // the model's density (model_density)
  std::vector<int> count;       // neighbours within h (neighbor_counts)
};

NeighbourSums neighbour_sums(const SimConfig& c, const ParticleState& s) {
  NeighbourSums sums;
  if (c->continuity()) {
    sums.density = model_density(c, s);
    sums.count = neighbor_counts(c, s);
  } else {
    sums.density = summation_density(c, s, &sums.count);
  }
  return sums;
}

double front_of(const SimConfig& c, const ParticleState& s, const std::vector<int>& count, int min_neighbors,
                const std::vector<std::uint8_t>* skip) {
  double front = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (count[i] >= min_neighbors && finite(s.position[i]) && !(skip && (*skip)[i]))
      front = std::max(front, s.position[i].x - c->box.min.x);
  return front;
}

Metrics metrics_of(const SimConfig& c, const ParticleState& s, const std::vector<std::uint8_t>* skip,
                   const NeighbourSums& sums) {
  const SimParams& p = c.params();
  Metrics m;
  m.particles = static_cast<std::int64_t>(s.size());
  const std::vector<double>& rho = sums.density;
  const double g = glm::length(p.gravity);
  const glm::dvec3 down = g > 0.0 ? p.gravity / g : glm::dvec3(0.0);
  double dev_sum = 0.0;
  m.density_min = std::numeric_limits<double>::infinity();
  m.density_max = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (skip && (*skip)[i]) {
      --m.particles;
      continue;
    }
    const bool ok = finite(s.position[i]) && finite(s.velocity[i]);
    if (!ok) {
      ++m.non_finite;
      continue;
    }
    for (int a = 0; a < p.dimension; ++a)
      if (s.position[i][a] < p.box.min[a] - p.h || s.position[i][a] > p.box.max[a] + p.h) {
        ++m.outside_box;
        break;
      }
    const double dev = std::abs(rho[i] / p.rest_density - 1.0) * 100.0;
    dev_sum += dev;
    m.density_dev_max_pct = std::max(m.density_dev_max_pct, dev);
    m.density_min = std::min(m.density_min, rho[i]);
    m.density_max = std::max(m.density_max, rho[i]);
    const double v2 = glm::dot(s.velocity[i], s.velocity[i]);
    m.kinetic_energy += 0.5 * p.mass * v2;
    // Height above the floor: the box side gravity points to.
    glm::dvec3 floor = p.box.min;
    for (int a = 0; a < 3; ++a)
      if (down[a] > 0.0) floor[a] = p.box.max[a];
    m.potential_energy += p.mass * g * -glm::dot(s.position[i] - floor, down);
    m.internal_energy += p.mass * eos_energy(p, rho[i]);
    m.momentum += p.mass * s.velocity[i];
    m.max_speed = std::max(m.max_speed, std::sqrt(v2));
  }
  const auto valid = m.particles - m.non_finite;
  m.density_dev_mean_pct = valid > 0 ? dev_sum / static_cast<double>(valid) : 0.0;
  if (valid == 0) m.density_min = 0.0;
  m.total_energy = m.kinetic_energy + m.potential_energy + m.internal_energy;
  m.max_step_move_h = m.max_speed * p.dt / p.h;
  m.surge_front = front_of(c, s, sums.count, 2, skip);
  return m;
}

}  // namespace

std::vector<double> density_at_positions(const SimConfig& c, const ParticleState& s) {
  return summation_density(c, s, nullptr);
}

std::vector<double> model_density(const SimConfig& c, const ParticleState& s) {
  if (!c->continuity()) return density_at_positions(c, s);
  if (s.density.size() != s.size())
    throw Error(cat("a continuity-density state without its densities (", s.density.size(), " for ", s.size(),
                    " particles)"));
  return s.density;
}

std::vector<int> neighbor_counts(const SimConfig& c, const ParticleState& s) {
  std::vector<int> count(s.size(), 0);
  for_each_neighbor_pair(c, s, [&](std::size_t i, std::size_t j, double) {
    if (i != j) ++count[i];
  });
  return count;
}

double surge_front(const SimConfig& c, const ParticleState& s, int min_neighbors,
                   const std::vector<std::uint8_t>* skip) {
  return front_of(c, s, neighbor_counts(c, s), min_neighbors, skip);
}

Metrics compute_metrics(const SimConfig& c, const ParticleState& s, const std::vector<std::uint8_t>* skip) {
  return metrics_of(c, s, skip, neighbour_sums(c, s));
}

StateDeviation compare_states(const SimConfig& c, const ParticleState& a, const ParticleState& b) {
  StateDeviation d;
  const std::size_t n = std::min(a.size(), b.size());
  double sum2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double e = glm::length(a.position[i] - b.position[i]);
    const double e_h = std::isfinite(e) ? e / c->h : std::numeric_limits<double>::infinity();
    d.max_position_h = std::max(d.max_position_h, e_h);
    sum2 += e_h * e_h;
    if (i < a.density.size() && i < b.density.size()) {
      const double r = std::abs(a.density[i] - b.density[i]) / c->rest_density;
      d.max_density_rel = std::max(d.max_density_rel, std::isfinite(r) ? r : std::numeric_limits<double>::infinity());
    }
  }
  d.rms_position_h = n > 0 ? std::sqrt(sum2 / static_cast<double>(n)) : 0.0;
  return d;
}

std::string_view to_string(BlowUp r) {
  switch (r) {
    case BlowUp::none: return "none";
    case BlowUp::non_finite: return "non_finite";
    case BlowUp::escaped: return "escaped";
    case BlowUp::density: return "density";
    case BlowUp::fast_move: return "fast_move";
    case BlowUp::energy_growth: return "energy_growth";
  }
  return "?";
}

BlowUpDetector::BlowUpDetector(const SimConfig& config, DetectorLimits limits)
    : config_(config), limits_(limits) {
  if (config->kernels != KernelNormalization::dimension) limits_.check_density = false;
}

BlowUpDetector::BlowUpDetector(const SimConfig& config, const std::vector<std::size_t>& started_outside,
                               DetectorLimits limits)
    : BlowUpDetector(config, limits) {
  if (started_outside.empty()) return;
  skip_.assign(static_cast<std::size_t>(config->particles), 0);
  for (const std::size_t i : started_outside)
    if (i < skip_.size()) skip_[i] = 1;
  verdict_.started_outside = static_cast<std::int64_t>(started_outside.size());
}

namespace {

// The box's extent along gravity (along y without gravity).
double height_along_gravity(const SimParams& p) {
  const double g = glm::length(p.gravity);
  const glm::dvec3 down = g > 0.0 ? p.gravity / g : glm::dvec3(0.0, -1.0, 0.0);
  double L = 0.0;
  for (int a = 0; a < p.dimension; ++a) L += std::abs(down[a]) * (p.box.max[a] - p.box.min[a]);
  return L;
}

double speed_bound_of(const SimConfig& c, const ParticleState& s, const std::vector<double>& density) {
  const SimParams& p = c.params();
  double v0 = 0.0, e0 = 0.0;
  for (const auto& v : s.velocity)
    if (finite(v)) v0 = std::max(v0, glm::length(v));
  for (const double rho : density) e0 = std::max(e0, eos_energy(p, rho));
  return std::sqrt(v0 * v0 + 2.0 * glm::length(p.gravity) * height_along_gravity(p) + 2.0 * e0);
}

}  // namespace

double speed_bound(const SimConfig& c, const ParticleState& s) { return speed_bound_of(c, s, model_density(c, s)); }


bool BlowUpDetector::fail(BlowUp reason, std::int64_t step, std::string message) {
  verdict_.stable = false;
  verdict_.reason = reason;
  verdict_.step = step;
  verdict_.message = std::move(message);
  return false;
}

bool BlowUpDetector::check(std::int64_t step, const ParticleState& s, const Metrics* given) {
  if (!verdict_.stable) return false;
  const bool skipping = !skip_.empty() && skip_.size() == s.size();
  auto skipped = [&](std::size_t i) { return skipping && skip_[i] != 0; };
  // Non-finite values first: everything else is meaningless then. Those of the particles that
  // started outside are counted, not judged.
  std::int64_t outside_non_finite = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (!finite(s.position[i]) || !finite(s.velocity[i])) {
      if (skipped(i)) {
        ++outside_non_finite;
        continue;
      }
      return fail(BlowUp::non_finite, step, cat("particle ", i, " has a non-finite position or velocity at step ", step));
    }
  verdict_.started_outside_non_finite = outside_non_finite;
  // One neighbour search serves the metrics, the speed bound and the density check.
  std::optional<NeighbourSums> sums_cache;
  const auto sums = [&]() -> const NeighbourSums& {
    if (!sums_cache) sums_cache = neighbour_sums(config_, s);
    return *sums_cache;
  };
  // The given metrics cover every particle; with particles judged apart they are recomputed.
  const Metrics m = given && !skipping ? *given : metrics_of(config_, s, skipping ? &skip_ : nullptr, sums());
  const SimParams& p = config_.params();
  if (!have_initial_) speed_limit_ = limits_.fast_speed_factor * speed_bound_of(config_, s, sums().density);
  const double escape_h = p.wall_model == WallModel::paper_one_wall
                              ? std::max(limits_.escape_h, limits_.escape_h_one_wall)
                              : limits_.escape_h;
  std::int64_t escaped = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (skipped(i)) continue;
    const glm::dvec3& x = s.position[i];
    for (int a = 0; a < p.dimension; ++a)
      if (x[a] < p.box.min[a] - escape_h * p.h || x[a] > p.box.max[a] + escape_h * p.h) {
        ++escaped;
        break;
      }
  }
  if (escaped > 0)
    return fail(BlowUp::escaped, step, cat(escaped, " particles more than ", escape_h,
                                           " h outside the box at step ", step));
  verdict_.max_step_move_h = std::max(verdict_.max_step_move_h, m.max_step_move_h);
  if (m.max_step_move_h > limits_.max_move_h) {
    if (skipping) {
      // The particles judged apart do work on the rest that the scene's energy does not bound
      // (DetectorLimits): a fast move is a warning only.
      if (verdict_.warning.empty())
        verdict_.warning = cat("a particle moves ", m.max_step_move_h, " h in one step at ", m.max_speed,
                               " at step ", step, ", pushed by the ", verdict_.started_outside,
                               " particles that started outside the box (judged apart: no speed or energy bound)");
    } else if (limits_.fast_speed_factor <= 0.0 || m.max_speed > speed_limit_) {
      return fail(BlowUp::fast_move, step,
                  cat("a particle moves ", m.max_step_move_h, " h in one step (limit ", limits_.max_move_h,
                      ") at ", m.max_speed, ", faster than the scene's energy allows (limit ", speed_limit_,
                      ") at step ", step));
    } else if (verdict_.warning.empty()) {
      verdict_.warning = cat("a particle moves ", m.max_step_move_h, " h in one step at step ", step,
                             ": the time step does not resolve it, but its speed ", m.max_speed,
                             " is within the energy bound (", speed_limit_, "): bounded, not a blow-up");
    }
  }
  if (limits_.check_density) {
    // High side over all particles. Low side only where a particle has a full neighbourhood:
    // free-surface and splash particles are legitimately light in SPH.
    const std::vector<double>& rho = sums().density;
    const std::vector<int>& count = sums().count;
    if (!have_initial_) {
      std::vector<int> sorted;
      for (std::size_t i = 0; i < count.size(); ++i)
        if (!skipped(i)) sorted.push_back(count[i]);
      std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
      interior_neighbors_ = sorted.empty() ? 0 : sorted[sorted.size() / 2];
    }
    // With the pressure clamped at zero a rarefied region feels no pressure at all (there is no
    // tension to resist it), so a low density is no sign of instability there: a dam break's
    // splashing flow at low resolution goes below -30 % among many neighbours (N = 400).
    const bool low_side = !p.clamp_pressure;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (skipped(i)) continue;
      const double dev = rho[i] / p.rest_density - 1.0;
      const bool interior = count[i] >= interior_neighbors_ && interior_neighbors_ > 0;
      if (dev > limits_.density_band || (low_side && interior && dev < -limits_.density_band))
        return fail(BlowUp::density, step, cat("particle ", i, " has density ", rho[i], " (", dev * 100.0,
                                               "% from rest, limit ", limits_.density_band * 100.0,
                                               "%) at step ", step));
    }
  }
  if (!have_initial_) {
    have_initial_ = true;
    initial_energy_ = m.total_energy;
    // Near zero (no gravity, a fluid at rest) the initial energy is no scale: any rounding
    // would count as growth. The floor: the whole mass falling 1 % of the box height.
    const double g = glm::length(p.gravity);
    const double fall = 0.01 * static_cast<double>(m.particles) * p.mass * (g > 0.0 ? g : 9.80665) * height_along_gravity(p);
    energy_scale_ = std::max({std::abs(m.total_energy), m.potential_energy + m.kinetic_energy + m.internal_energy, fall});
    if (energy_scale_ <= 0.0) energy_scale_ = 1e-300;
  } else if (!skipping && m.total_energy > initial_energy_ + limits_.energy_growth * energy_scale_) {
    return fail(BlowUp::energy_growth, step,
                cat("total energy grew from ", initial_energy_, " to ", m.total_energy, " (limit +",
                    limits_.energy_growth * 100.0, "%) at step ", step));
  }
  return true;
}

}  // namespace sph
