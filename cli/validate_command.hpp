#pragma once
// `sph validate`: the accuracy and stability studies of core/studies, each writing a
// JSON file into --out (schemas in core/studies/README.md); scripts/validate_plots.py draws them.
#include <memory>

#include "cli/simulation_options.hpp"

namespace sph::cli {

std::unique_ptr<Subcommand> make_validate_command();

}  // namespace sph::cli
