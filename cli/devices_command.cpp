// sph devices: every registered backend's devices with API and driver versions (the indices
// --device takes); --json also writes the list.
#include <cstdio>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "core/backend.hpp"
#include "core/io.hpp"

namespace sph::cli {

namespace {

class DevicesCommand : public Subcommand {
 public:
  CLI::App* setup(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand("devices", "List every backend's devices with API and driver versions");
    sub->add_option("--json", json_path_, "also write the list as JSON");
    return sub;
  }
  int run() override {
    nlohmann::json all = nlohmann::json::array();
    for (const auto& f : BackendRegistry::instance().all()) {
      try {
        const auto devices = f.enumerate();
        if (devices.empty()) std::printf("%-7s no device\n", f.name.c_str());
        int index = 0;
        for (const auto& d : devices) {
          std::printf("%-7s [%d] %s | %s %s | driver %s%s\n", f.name.c_str(), index++, d.device.c_str(),
                      d.api.c_str(), d.api_version.c_str(), d.driver.c_str(), d.software ? " | software" : "");
          all.push_back(to_json(d));
        }
      } catch (const std::exception& e) {
        std::printf("%-7s unavailable: %s\n", f.name.c_str(), e.what());
      }
    }
    if (!json_path_.empty()) write_json_atomically(json_path_, all);
    return 0;
  }

 private:
  std::string json_path_;
};

}  // namespace

std::unique_ptr<Subcommand> make_devices_command() { return std::make_unique<DevicesCommand>(); }

}  // namespace sph::cli
