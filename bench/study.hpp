#pragma once
// What sph-bench measures: the user's study flags turned into a list of benchmark cases, each one
// backend x scene x neighbour mode x particle count x work-group size x mode. Planning is pure
// (no device is touched), so it is checked before anything runs and unit-tested directly.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/backend.hpp"
#include "core/scene.hpp"
#include "core/sim_config.hpp"

namespace sph::bench {

enum class Mode { compute, frame };
std::string_view to_string(Mode);
Mode parse_mode(std::string_view);  // throws InvalidInput

// The paper's studies (Gunadi & Yugopuspito; their numbers in scripts/report.py).
inline constexpr std::int64_t kPaperCounts[] = {5000, 10000, 20000, 30000, 40000, 50000, 60000};
inline constexpr std::int64_t kPaperWorkgroups[] = {16, 32, 64, 128, 256, 512, 1024};
inline constexpr std::int64_t kPaperWorkgroup = 128;       // Table I
inline constexpr std::int64_t kPaperFigureParticles = 20000;  // Fig. 1

// The study flags exactly as typed; nullopt means "not given" (an empty value given is an error).
struct StudyOptions {
  std::optional<std::string> sweep;       // paper (both studies) | particles | workgroup
  std::optional<std::string> backends;    // comma list; default: every GPU-API backend with a device here
  std::optional<std::string> scene;       // built-in name or scene file; default: dam_break
  std::optional<std::string> preset;      // default: paper
  std::optional<std::string> counts;      // count list (--particles / --counts)
  std::optional<std::string> workgroups;  // count list (--wg)
  std::optional<std::string> modes;       // comma list; default: compute,frame
  std::optional<std::string> neighbours;  // comma list; default: the preset's own mode
  std::vector<std::string> overrides;     // --set key=value
  // --variant key=value[,key=value...], repeatable: each is measured beside the baseline. Keys
  // are backend tuning keys (BackendFactory::tuning; the variant runs on the backends that have
  // them all) or --set keys (every backend).
  std::vector<std::string> variants;
};

// One key=value of a variant, as given.
struct VariantSetting {
  std::string key, value;
  bool operator==(const VariantSetting&) const = default;
};

struct Case {
  std::string backend;
  std::string scene;       // the scene's name (a file's "name" field for scene files)
  NeighborMode neighbor = NeighborMode::brute;  // as requested (automatic stays; the label says what ran)
  std::int64_t particles = 0;
  std::uint32_t workgroup = 0;
  Mode mode = Mode::compute;
  Overrides overrides;     // the user's --set keys and this case's variant's (the sweep axes are above)
  Tuning tuning;           // the backend tuning keys of this case's variant (empty: the baseline)
  std::vector<VariantSetting> variant;  // this case's variant (empty: the baseline)

  // backend/scene/neighbour/n:N/wg:W/mode:M[/key:value...]: filtering on the first part gives
  // one backend's column, and the same case on two backends differs only there; a variant's
  // settings follow, in the order given.
  std::string name() const;
};

struct Study {
  std::string kind;  // paper | particles | workgroup
  std::vector<std::vector<VariantSetting>> variants;  // as planned (the baseline not included)
  SceneSpec scene;
  Preset preset = Preset::paper;
  std::vector<std::string> backends;  // in registry order, each used by at least one case
  std::vector<Case> cases;            // the run order
};

// Turns flags into cases and validates every case's configuration (build_scene), so a bad flag
// or value fails here with InvalidInput and one sentence. `registered` lists the backends this
// binary has; `with_device` those GPU-API backends with a usable device (the default set).
// `tuning` holds each registered backend's tuning keys (none: no variant may use one).
Study plan_study(const StudyOptions& options, const std::vector<std::string>& registered,
                 const std::vector<std::string>& with_device,
                 const std::map<std::string, std::vector<TuningKey>>& tuning = {});

// The scene a case runs, built exactly as planning validated it.
Scene build_case_scene(const Study& study, const Case& c);

// Google Benchmark's --benchmark_filter semantics on our names: a POSIX extended regular
// expression searched anywhere in the name; a leading '-' negates; "" and "all" match all.
// Throws InvalidInput for a malformed expression.
std::vector<Case> filter_cases(const std::vector<Case>& cases, const std::string& filter);

}  // namespace sph::bench
