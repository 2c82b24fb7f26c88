#include "bench/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "core/format.hpp"

namespace sph::bench {

namespace {

// v with `digits` significant digits (%g).
std::string number(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

// "timed by GPU timestamps" / "by the wall clock".
std::string clock_words(const std::string& clock) {
  return clock == "gpu_timestamp" ? "GPU timestamps" : "the wall clock";
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

std::optional<SummaryEntry> summary_entry(const std::vector<benchmark::BenchmarkReporter::Run>& runs) {
  if (runs.empty()) return std::nullopt;
  const std::string name = runs.front().run_name.str();
  const auto slash = name.find('/');
  if (slash == std::string::npos || name.rfind("calibration/", 0) == 0) return std::nullopt;
  SummaryEntry e;
  e.backend = name.substr(0, slash);
  e.config = name.substr(slash + 1);
  std::vector<double> rates, updates;
  for (const auto& r : runs) {
    if (r.error_occurred) return std::nullopt;  // any failed repetition: not a timing
    if (r.run_type != benchmark::BenchmarkReporter::Run::RT_Iteration) continue;
    const auto s = r.counters.find("steps_per_s");
    const auto u = r.counters.find("particle_updates_per_s");
    if (s == r.counters.end() || u == r.counters.end()) return std::nullopt;
    rates.push_back(s->second.value);
    updates.push_back(u->second.value);
    std::istringstream label(r.report_label);
    for (std::string token; label >> token;)
      if (token.rfind("clock:", 0) == 0) e.clock = token.substr(6);
  }
  if (rates.empty()) return std::nullopt;
  e.steps_per_s = median(rates);
  e.particle_updates_per_s = median(updates);
  return e;
}

std::vector<std::string> summary_lines(const std::vector<std::string>& backends,
                                       const std::vector<SummaryEntry>& entries) {
  std::map<std::string, std::map<std::string, const SummaryEntry*>> by_backend;  // backend -> config -> entry
  for (const auto& e : entries)
    if (e.steps_per_s > 0.0 && std::isfinite(e.steps_per_s)) by_backend[e.backend][e.config] = &e;
  std::vector<std::string> lines;
  for (std::size_t i = 0; i < backends.size(); ++i)
    for (std::size_t j = i + 1; j < backends.size(); ++j) {
      const auto a = by_backend.find(backends[i]);
      const auto b = by_backend.find(backends[j]);
      if (a == by_backend.end() || b == by_backend.end()) continue;
      double log_sum = 0.0, lo = INFINITY, hi = 0.0;
      int matching = 0, mixed = 0;
      std::string clock_a, clock_b;
      for (const auto& [config, ea] : a->second) {
        const auto eb = b->second.find(config);
        if (eb == b->second.end()) continue;
        const double r = ea->steps_per_s / eb->second->steps_per_s;
        log_sum += std::log(r);
        lo = std::min(lo, r);
        hi = std::max(hi, r);
        ++matching;
        if (ea->clock != eb->second->clock) {
          ++mixed;
          clock_a = ea->clock;
          clock_b = eb->second->clock;
        }
      }
      if (matching == 0) continue;
      const double geomean = std::exp(log_sum / matching);
      std::string line = cat("summary: ", backends[i], "/", backends[j], " steps/s ratio, geometric mean over ",
                             matching, matching == 1 ? " matching entry: " : " matching entries: ",
                             number(geomean, 3), "x");
      if (matching > 1) line += cat(" (range ", number(lo, 3), "x to ", number(hi, 3), "x)");
      lines.push_back(line);
      if (mixed > 0)
        lines.push_back(cat("summary: warning: ", mixed, " of these ", matching, " ratios compare different clocks (",
                            backends[i], " timed by ", clock_words(clock_a), ", ", backends[j], " by ",
                            clock_words(clock_b), "): not a like-for-like comparison"));
    }
  for (const auto& name : backends) {
    const auto it = by_backend.find(name);
    if (it == by_backend.end()) continue;
    const SummaryEntry* best = nullptr;
    for (const auto& [config, e] : it->second)
      if (!best || e->particle_updates_per_s > best->particle_updates_per_s) best = e;
    if (!best) continue;
    lines.push_back(cat("summary: best ", name, " (most particle updates/s): ", best->config, ", ",
                        number(best->steps_per_s, 4), " steps/s, ",
                        number(best->particle_updates_per_s, 3), " particle updates/s (", best->clock, " clock)"));
  }
  return lines;
}

}  // namespace sph::bench
