// sph scenes: the built-in scenes with each preset's parameters, the presets and the override
// keys; --json prints one built-in scene as a scene file.
#include <cstdio>
#include <iostream>
#include <optional>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "core/scene.hpp"

namespace sph::cli {

namespace {

class ScenesCommand : public Subcommand {
 public:
  CLI::App* setup(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand("scenes", "List built-in scenes, presets and override keys");
    sub->add_option("--json", json_scene_, "print this built-in scene as a JSON scene file");
    return sub;
  }
  int run() override {
    if (!json_scene_.empty()) {
      std::cout << scene_to_json(find_builtin_scene(json_scene_)).dump(2) << '\n';
      return 0;
    }
    std::cout << "Scenes (use a name, or a path to a .json scene file):\n";
    for (const auto& s : builtin_scenes()) {
      std::printf("  %-16s %dD, default N %lld: %s\n", s.name.c_str(), s.dimension,
                  static_cast<long long>(s.default_particles), s.description.c_str());
      for (Preset preset : {Preset::paper, Preset::physical}) {
        if (preset == Preset::paper && s.dimension == 3) continue;
        const Scene sc = build_scene(s, preset, std::nullopt);
        const SimParams& p = sc.config.params();
        std::printf("      %-8s spacing %.4g h %.4g mass %.4g rho0 %g k %.4g mu %.4g g %.6g dt %.4g walls %s\n",
                    std::string(to_string(preset)).c_str(), sc.spacing, p.h, p.mass, p.rest_density, p.stiffness,
                    p.viscosity, -p.gravity.y, p.dt, std::string(to_string(p.wall_model)).c_str());
      }
    }
    std::cout << "\nPresets: paper (the paper's kernels and constants, 2D; --set layout=authors for its programs' own start), "
                 "physical (SI, normalised kernels, CFL dt)\n";
    std::cout << "\nOverride keys (--set key=value, or \"overrides\" in a scene file):\n";
    for (const auto& k : override_keys()) std::printf("  %-20s %s\n", k.name.c_str(), k.help.c_str());
    return 0;
  }

 private:
  std::string json_scene_;
};

}  // namespace

std::unique_ptr<Subcommand> make_scenes_command() { return std::make_unique<ScenesCommand>(); }

}  // namespace sph::cli
