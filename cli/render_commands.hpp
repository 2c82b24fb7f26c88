#pragma once
// The subcommands that draw the particles: `sph view` (a window) and `sph render` (PNG frames,
// headless), and what they share.
#include <filesystem>
#include <memory>
#include <string>

#include "cli/simulation_options.hpp"

namespace sph::cli {

std::unique_ptr<Subcommand> make_view_command();
std::unique_ptr<Subcommand> make_render_command();

// An executable on PATH, or empty.
std::filesystem::path find_on_path(const std::string& program);

}  // namespace sph::cli
