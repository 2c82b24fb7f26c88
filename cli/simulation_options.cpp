#include "cli/simulation_options.hpp"

#include <iostream>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/json_input.hpp"
#include "core/parse.hpp"

namespace sph::cli {

void SimulationOptions::add_to(CLI::App& app, bool with_backend) {
  if (with_backend)
    app.add_option("-b,--backend", backend, "cpu | vulkan | opengl (see `sph devices`)")
        ->capture_default_str();
  app.add_option("-s,--scene", scene, "a built-in scene (see `sph scenes`) or a .json scene file")
      ->capture_default_str();
  app.add_option("-p,--preset", preset, "paper | physical")->capture_default_str();
  app.add_option("-n,--particles", particles, "particle count (e.g. 20000 or 2e4; default: the scene's)");
  app.add_option("--set", overrides, "parameter override key=value, repeatable (see `sph scenes`)");
  app.add_option("--neighbour,--neighbor", neighbor, "brute | brute_tiled | grid | auto");
  app.add_option("--wg,--workgroup-size", workgroup, "compute work-group size (default 128)");
  app.add_option("--device", device, "device index or name substring (default: the best one)");
  app.add_flag("--validate", validate,
               "Vulkan validation layer with synchronization validation, GL KHR_debug; any message is an error "
               "(exit code 1, after the results are written)");
  app.add_option("--tune", tuning,
                 "backend tuning key=value, repeatable: an experiment that changes how the backend runs the same "
                 "kernels (keys: sph-bench --help)");
}

Tuning SimulationOptions::tuning_map() const {
  Tuning t;
  for (const auto& assignment : tuning) {
    const auto eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == assignment.size())
      throw InvalidInput(cat("--tune '", text_excerpt(assignment), "' is not key=value"));
    const std::string key = assignment.substr(0, eq);
    if (t.count(key)) throw InvalidInput(cat("--tune: key '", key, "' given twice"));
    t[key] = assignment.substr(eq + 1);
  }
  check_tuning(backend, BackendRegistry::instance().find(backend).tuning, t);
  return t;
}

RunChoices SimulationOptions::choices() const {
  RunChoices c;
  if (!neighbor.empty()) c.neighbor = parse_neighbor_mode(neighbor);
  if (!workgroup.empty())
    c.workgroup_size = read_override("workgroup_size", parse_count(workgroup, "work-group size")).workgroup_size;
  return c;
}

Scene SimulationOptions::build() const {
  const SceneSpec spec = load_scene(scene);
  const Preset p = parse_preset(preset);
  Overrides o;
  for (const auto& assignment : overrides) parse_override(assignment, o);
  const RunChoices c = choices();
  std::optional<std::int64_t> n;
  if (!particles.empty()) n = parse_count(particles, "particle count");
  Scene built = build_scene(spec, p, n, o, c);
  for (const auto& w : built.warnings) std::cerr << "sph: warning: " << w << '\n';
  return built;
}

BackendOptions SimulationOptions::backend_options() const {
  BackendOptions b;
  b.validate = validate;
  b.device_selector = device;
  return b;
}

std::unique_ptr<Backend> SimulationOptions::make_backend() const {
  return BackendRegistry::instance().create(backend, backend_options());
}

ValidationCounter::ValidationCounter(bool active, std::string prefix) : prefix_(std::move(prefix)) {
  if (active) messages_.emplace([this](const std::string& m) { std::cerr << prefix_ << "backend message: " << m << '\n'; });
}

std::size_t ValidationCounter::count() { return messages_ ? messages_->count() : 0; }

void ValidationCounter::check() {
  const std::size_t n = count();
  if (n > 0)
    throw Error(cat(n, " validation or debug message", n == 1 ? "" : "s", " reported (above): the run is not clean"));
}

}  // namespace sph::cli
