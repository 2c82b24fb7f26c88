#include "bench/study.hpp"

#include <algorithm>
#include <regex.h>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/parse.hpp"

namespace sph::bench {

std::string_view to_string(Mode m) { return m == Mode::compute ? "compute" : "frame"; }

Mode parse_mode(std::string_view s) {
  if (s == "compute") return Mode::compute;
  if (s == "frame") return Mode::frame;
  throw InvalidInput(cat("unknown mode '", s, "' (known: compute, frame)"));
}

std::string Case::name() const {
  std::string out =
      cat(backend, '/', scene, '/', to_string(neighbor), "/n:", particles, "/wg:", workgroup, "/mode:", to_string(mode));
  for (const auto& s : variant) out += cat('/', s.key, ':', s.value);
  return out;
}

namespace {

// First occurrence wins: a list that repeats a value measures it once, in the order given.
template <class T>
std::vector<T> unique_in_order(const std::vector<T>& values) {
  std::vector<T> out;
  for (const auto& v : values)
    if (std::find(out.begin(), out.end(), v) == out.end()) out.push_back(v);
  return out;
}

std::vector<std::string> parse_name_list(const std::string& text, const std::string& what) {
  if (text.empty()) throw InvalidInput(cat(what, ": empty list"));
  std::vector<std::string> out;
  for (const auto& item : split(text, ',')) {
    if (item.empty()) throw InvalidInput(cat(what, ": empty entry in '", text, "'"));
    out.push_back(item);
  }
  return unique_in_order(out);
}

// Particle counts are checked where every count is (SimConfig's rule, when planning builds each
// case's scene).
std::vector<std::int64_t> particle_counts(const std::string& text) {
  return unique_in_order(parse_count_list(text, "particle count"));
}

// Each read by the workgroup_size --set key's parser and range.
std::vector<std::int64_t> workgroup_sizes(const std::string& text) {
  auto values = parse_count_list(text, "work-group size");
  for (auto v : values) (void)read_override("workgroup_size", v);
  return unique_in_order(values);
}

std::vector<std::string> choose_backends(const StudyOptions& o, const std::vector<std::string>& registered,
                                         const std::vector<std::string>& with_device) {
  if (o.backends) {
    auto names = parse_name_list(*o.backends, "--backends");
    for (const auto& n : names)
      if (std::find(registered.begin(), registered.end(), n) == registered.end()) {
        std::string known;
        for (const auto& r : registered) known += (known.empty() ? "" : ", ") + r;
        throw InvalidInput(cat("unknown backend '", n, "' (known: ", known, ")"));
      }
    // Registry order (cpu, vulkan, opengl), so tables read the same whatever the flag's order.
    std::vector<std::string> ordered;
    for (const auto& r : registered)
      if (std::find(names.begin(), names.end(), r) != names.end()) ordered.push_back(r);
    return ordered;
  }
  // The CPU reference is far too slow for the paper's counts: only when named.
  std::vector<std::string> names;
  for (const auto& r : registered)
    if (r != "cpu" && std::find(with_device.begin(), with_device.end(), r) != with_device.end())
      names.push_back(r);
  if (names.empty())
    throw Unsupported("no GPU-API backend (vulkan, opengl) has a usable device here; "
                      "name one with --backends (--backends cpu runs the slow CPU reference)");
  return names;
}

struct Axes {
  std::string kind;
  // Each study is a grid of counts x work-group sizes; the paper's default is two of them.
  std::vector<std::pair<std::vector<std::int64_t>, std::vector<std::int64_t>>> grids;
};

Axes choose_axes(const StudyOptions& o) {
  const std::vector<std::int64_t> paper_counts(std::begin(kPaperCounts), std::end(kPaperCounts));
  const std::vector<std::int64_t> paper_wgs(std::begin(kPaperWorkgroups), std::end(kPaperWorkgroups));
  const std::string kind = o.sweep.value_or("paper");
  if (kind == "paper") {
    if (o.counts || o.workgroups)
      throw InvalidInput("--particles/--counts and --wg choose the values of one sweep: add "
                         "--sweep particles or --sweep workgroup (the default runs the paper's two studies)");
    return {kind, {{paper_counts, {kPaperWorkgroup}}, {{kPaperFigureParticles}, paper_wgs}}};
  }
  if (kind == "particles")
    return {kind, {{o.counts ? particle_counts(*o.counts) : paper_counts,
                    o.workgroups ? workgroup_sizes(*o.workgroups) : std::vector<std::int64_t>{kPaperWorkgroup}}}};
  if (kind == "workgroup")
    return {kind, {{o.counts ? particle_counts(*o.counts) : std::vector<std::int64_t>{kPaperFigureParticles},
                    o.workgroups ? workgroup_sizes(*o.workgroups) : paper_wgs}}};
  throw InvalidInput(cat("unknown sweep '", kind, "' (known: paper, particles, workgroup)"));
}

// The backends that declare `key` as a tuning key (none: it is a --set key).
std::vector<std::string> tuning_owners(const std::string& key, const std::map<std::string, std::vector<TuningKey>>& tuning) {
  std::vector<std::string> out;
  for (const auto& [backend, keys] : tuning)
    if (std::any_of(keys.begin(), keys.end(), [&](const TuningKey& k) { return k.name == key; })) out.push_back(backend);
  return out;
}

// Whether a variant runs on `backend`: every tuning key in it is one of that backend's.
bool applies_to(const std::vector<VariantSetting>& variant, const std::string& backend,
                const std::map<std::string, std::vector<TuningKey>>& tuning) {
  for (const auto& s : variant) {
    const auto owners = tuning_owners(s.key, tuning);
    if (!owners.empty() && std::find(owners.begin(), owners.end(), backend) == owners.end()) return false;
  }
  return true;
}

// A --variant: key=value pairs, each key a tuning key of some registered backend or a --set key.
std::vector<VariantSetting> parse_variant(const std::string& text,
                                          const std::map<std::string, std::vector<TuningKey>>& tuning) {
  if (text.empty()) throw InvalidInput("--variant: empty (give key=value[,key=value...])");
  std::vector<VariantSetting> out;
  for (const auto& item : split(text, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size())
      throw InvalidInput(cat("--variant '", text, "': '", item, "' is not key=value"));
    VariantSetting s{canonical_override_key(item.substr(0, eq)), item.substr(eq + 1)};
    for (const auto& earlier : out)
      if (earlier.key == s.key) throw InvalidInput(cat("--variant '", text, "': key '", s.key, "' given twice"));
    const auto owners = tuning_owners(s.key, tuning);
    for (const auto& backend : owners) check_tuning(backend, tuning.at(backend), {{s.key, s.value}});
    if (owners.empty()) {
      const auto& set_keys = override_keys();
      if (std::none_of(set_keys.begin(), set_keys.end(), [&](const OverrideKey& k) { return k.name == s.key; })) {
        std::string list;
        for (const auto& [backend, keys] : tuning)
          for (const auto& k : keys) list += (list.empty() ? "" : ", ") + k.name;
        throw InvalidInput(cat("--variant: unknown key '", s.key, "' (backend tuning keys: ",
                               list.empty() ? std::string("none") : list, "; or any --set key, see `sph scenes`)"));
      }
      if (s.key == "workgroup_size" || s.key == "neighbor")
        throw InvalidInput(cat("--variant: ", s.key, " is a sweep axis: use ", s.key == "neighbor" ? "--neighbour" : "--wg"));
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace

Study plan_study(const StudyOptions& o, const std::vector<std::string>& registered,
                 const std::vector<std::string>& with_device,
                 const std::map<std::string, std::vector<TuningKey>>& tuning) {
  Study study;
  const Axes axes = choose_axes(o);
  study.kind = axes.kind;
  study.scene = load_scene(o.scene.value_or("dam_break"));
  study.preset = parse_preset(o.preset.value_or("paper"));

  Overrides user;
  for (const auto& assignment : o.overrides) parse_override(assignment, user);
  for (const char* owned : {"workgroup_size", "neighbor"})
    if (user.count(owned))
      throw InvalidInput(cat("--set ", owned, " is a sweep axis here: use ",
                             std::string_view(owned) == "neighbor" ? "--neighbour" : "--wg"));

  std::vector<Mode> modes;
  for (const auto& m : parse_name_list(o.modes.value_or("compute,frame"), "--mode"))
    modes.push_back(parse_mode(m));

  // No --neighbour: the preset's own mode (or the scene's), resolved once so the name says what
  // was asked for.
  std::vector<NeighborMode> neighbours;
  if (!o.neighbours) {
    // Built at the sweep's first count: the scene's default count may not fit the scene at all.
    const std::int64_t first = axes.grids.front().first.front();
    neighbours.push_back(build_scene(study.scene, study.preset, first, user).config->neighbor_mode);
  } else {
    for (const auto& n : parse_name_list(*o.neighbours, "--neighbour")) neighbours.push_back(parse_neighbor_mode(n));
    neighbours = unique_in_order(neighbours);
  }

  const auto backends = choose_backends(o, registered, with_device);
  // The baseline first, then each --variant in the order given (a repeated one once).
  std::vector<std::vector<VariantSetting>> variants{{}};
  for (const auto& text : o.variants) {
    auto v = parse_variant(text, tuning);
    if (std::none_of(backends.begin(), backends.end(), [&](const std::string& b) { return applies_to(v, b, tuning); })) {
      std::string names;
      for (const auto& b : backends) names += (names.empty() ? "" : ", ") + b;
      throw InvalidInput(cat("--variant '", text, "' needs tuning keys that none of this sweep's backends (", names,
                             ") has"));
    }
    if (std::find(variants.begin(), variants.end(), v) == variants.end()) variants.push_back(std::move(v));
  }
  study.variants.assign(variants.begin() + 1, variants.end());

  // Unique (count, work-group) points of all grids, in order: the paper's two studies share
  // (20000, 128), measured once.
  std::vector<std::pair<std::int64_t, std::int64_t>> points;
  for (const auto& [counts, wgs] : axes.grids)
    for (auto n : counts)
      for (auto wg : wgs) points.emplace_back(n, wg);
  points = unique_in_order(points);

  // Backends innermost: the same case runs back to back on each API, so slow drifts (clocks,
  // temperature) affect both columns alike.
  // A point's variants run back to back too, so that each is compared with its own baseline.
  for (Mode mode : modes)
    for (const NeighborMode neighbor : neighbours)
      for (const auto& [n, wg] : points)
        for (const auto& variant : variants)
          for (const auto& backend : backends) {
            if (!applies_to(variant, backend, tuning)) continue;
            Case c;
            c.backend = backend;
            c.scene = study.scene.name;
            c.neighbor = neighbor;
            c.particles = n;
            c.workgroup = static_cast<std::uint32_t>(wg);
            c.mode = mode;
            c.overrides = user;
            c.variant = variant;
            for (const auto& s : variant) {
              if (!tuning_owners(s.key, tuning).empty())
                c.tuning[s.key] = s.value;
              else
                parse_override(s.key + "=" + s.value, c.overrides);
            }
            study.cases.push_back(std::move(c));
          }

  // Every configuration is validated now, before anything runs (one per point, neighbour and
  // variant: a variant's --set keys change the scene).
  for (const auto& c : study.cases)
    if (c.backend == backends.front() && c.mode == modes.front()) build_case_scene(study, c);
  study.backends = backends;
  return study;
}

Scene build_case_scene(const Study& study, const Case& c) {
  return build_scene(study.scene, study.preset, c.particles, c.overrides, RunChoices{c.neighbor, c.workgroup});
}

std::vector<Case> filter_cases(const std::vector<Case>& cases, const std::string& filter) {
  if (filter.empty() || filter == "all") return cases;
  const bool negative = filter[0] == '-';
  const std::string pattern = negative ? filter.substr(1) : filter;
  regex_t re;
  if (const int rc = regcomp(&re, pattern.c_str(), REG_EXTENDED | REG_NOSUB); rc != 0) {
    char why[256];
    regerror(rc, &re, why, sizeof why);
    throw InvalidInput(cat("--benchmark_filter: '", filter, "' is not a regular expression (", why, ")"));
  }
  std::vector<Case> out;
  for (const auto& c : cases)
    if ((regexec(&re, c.name().c_str(), 0, nullptr, 0) == 0) != negative) out.push_back(c);
  regfree(&re);
  return out;
}

}  // namespace sph::bench
