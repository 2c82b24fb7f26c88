#pragma once
// The subcommands of `sph`, one file each (run_command.cpp, scenes_command.cpp, ...). Each
// registers its options on CLI11 and runs after parsing; Commands lists them.
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace sph::cli {

class Subcommand {
 public:
  virtual ~Subcommand() = default;
  virtual CLI::App* setup(CLI::App& app) = 0;
  virtual int run() = 0;
};

std::unique_ptr<Subcommand> make_run_command();       // run_command.cpp
std::unique_ptr<Subcommand> make_scenes_command();    // scenes_command.cpp
std::unique_ptr<Subcommand> make_devices_command();   // devices_command.cpp
std::unique_ptr<Subcommand> make_view_command();      // view_command.cpp
std::unique_ptr<Subcommand> make_render_command();    // render_command.cpp
std::unique_ptr<Subcommand> make_validate_command();  // validate_command.cpp

// Every subcommand, set up on `app`.
class Commands {
 public:
  explicit Commands(CLI::App& app);
  ~Commands();
  int run();  // runs whichever subcommand was selected

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sph::cli
