#pragma once
// The subcommands that draw the particles: `sph view` (a window) and `sph render` (PNG frames,
// headless), and what they share.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>

#include "cli/simulation_options.hpp"

namespace sph::cli {

std::unique_ptr<Subcommand> make_view_command();
std::unique_ptr<Subcommand> make_render_command();

// An executable on PATH, or empty.
std::filesystem::path find_on_path(const std::string& program);

// With --validate: every validation/debug message is printed and counted; check() turns any
// into an error, so a run that was not clean exits with code 1.
class ValidationCounter {
 public:
  explicit ValidationCounter(bool active);
  ~ValidationCounter();
  ValidationCounter(const ValidationCounter&) = delete;
  ValidationCounter& operator=(const ValidationCounter&) = delete;
  void check();

 private:
  bool active_;
  std::mutex mutex_;
  std::size_t count_ = 0;
};

}  // namespace sph::cli
