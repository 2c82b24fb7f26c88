// sph: run one simulation on one backend, list scenes and devices.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <new>
#include <optional>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "core/io.hpp"

namespace {

// An option given an empty value ("-n ''", "--json=") is refused rather than read as the
// option's default. --prefix is the exception: its default is the empty prefix.
void refuse_empty_values(const CLI::App& app) {
  for (const CLI::Option* option : app.get_options()) {
    if (option->get_expected_min() == 0 || option->count() == 0 || option->get_name() == "--prefix") continue;
    for (const auto& value : option->results())
      if (value.empty()) throw sph::InvalidInput(sph::cat(option->get_name(), ": empty value"));
  }
  for (const CLI::App* sub : app.get_subcommands()) refuse_empty_values(*sub);
}

// Everything printed to stdout reached it (`sph scenes > /dev/full` is an error, exit code 1).
int finish(int code) {
  try {
    sph::finish_standard_output();
  } catch (const sph::Error& e) {
    std::cerr << "sph: error: " << e.what() << '\n';
    return code == 0 ? 1 : code;
  }
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sph: one SPH fluid simulation on Vulkan, OpenGL or the CPU reference", "sph"};
  app.require_subcommand(1);
  app.set_version_flag("--version", sph::version_line("sph"), "Print the version, git commit and build type, and exit");
  app.set_help_all_flag("--help-all", "Help for every subcommand");
  sph::cli::Commands commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return finish(app.exit(e));
  } catch (const CLI::CallForAllHelp& e) {
    return finish(app.exit(e));
  } catch (const CLI::CallForVersion& e) {
    return finish(app.exit(e));
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    if (const auto nl = what.find('\n'); nl != std::string::npos) what.resize(nl);
    std::cerr << "sph: usage error: " << what << " (see --help)\n";
    return 2;
  }
  try {
    refuse_empty_values(app);
    return finish(commands.run());
  } catch (const sph::Error& e) {
    std::cerr << "sph: error: " << e.what() << '\n';
    return e.exit_code();
  } catch (const std::bad_alloc&) {
    std::cerr << "sph: error: out of host memory (an allocation failed: fewer particles, or more memory)\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "sph: internal error: " << e.what() << '\n';
    return 1;
  }
}
