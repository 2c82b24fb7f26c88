#pragma once
// The options every simulation-running subcommand shares (run, validate, view, render): which
// backend and device, which scene, preset, count and overrides.
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/backend.hpp"
#include "core/run_support.hpp"
#include "core/scene.hpp"

namespace sph::cli {

struct SimulationOptions {
  std::string backend = "cpu";
  std::string scene = "dam_break";
  std::string preset = "paper";
  std::string particles;  // parsed by parse_count (accepts 2e4); empty: the scene's default
  std::vector<std::string> overrides;  // --set key=value: the JSON override map
  std::string neighbor;                // --neighbour as typed; empty: the --set key's, else the preset's
  std::string workgroup;               // --wg as typed; empty: the --set key's, else 128
  std::string device;
  bool validate = false;
  std::vector<std::string> tuning;     // --tune key=value: the backend's tuning keys

  void add_to(CLI::App& app, bool with_backend = true);
  Scene build() const;  // throws InvalidInput
  // --neighbour and --wg, typed (each read by its --set key's parser and range).
  RunChoices choices() const;
  // The --tune settings, checked against the backend's declared keys (InvalidInput).
  Tuning tuning_map() const;
  std::unique_ptr<Backend> make_backend() const;
  BackendOptions backend_options() const;
};

// --validate, one rule for every command: from before the first backend starts until after the
// last one is torn down, every validation/debug message is printed (with `prefix`) and counted;
// check() then turns any into an error (exit code 1), after the command's results are written.
class ValidationCounter {
 public:
  ValidationCounter(bool active, std::string prefix);
  std::size_t count();
  void check();

 private:
  std::string prefix_;
  std::optional<MessageCollector> messages_;  // set while active
};

}  // namespace sph::cli
