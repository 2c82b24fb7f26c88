#pragma once
// The subcommands of `sph`. Each registers its options on construction and runs after parsing.
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace sph::cli {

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
