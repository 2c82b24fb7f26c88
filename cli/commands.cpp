#include "cli/commands.hpp"

namespace sph::cli {

struct Commands::Impl {
  std::vector<std::pair<CLI::App*, std::unique_ptr<Subcommand>>> subcommands;
};

Commands::Commands(CLI::App& app) : impl_(std::make_unique<Impl>()) {
  std::vector<std::unique_ptr<Subcommand>> all;
  all.push_back(make_run_command());
  all.push_back(make_scenes_command());
  all.push_back(make_devices_command());
  all.push_back(make_view_command());
  all.push_back(make_render_command());
  all.push_back(make_validate_command());
  for (auto& s : all) {
    CLI::App* sub = s->setup(app);
    impl_->subcommands.emplace_back(sub, std::move(s));
  }
}

Commands::~Commands() = default;

int Commands::run() {
  for (auto& [app, command] : impl_->subcommands)
    if (app->parsed()) return command->run();
  return 2;
}

}  // namespace sph::cli
