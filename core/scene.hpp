#pragma once
// Scenes as data: lattice blocks and explicit particles in a box, plus parameter overrides.
// A scene is turned into a validated SimConfig and its initial ParticleState for a particle count
// and a preset (see presets.hpp). Built-in scenes and scene files share this one description.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/overrides.hpp"
#include "core/particle_state.hpp"
#include "core/sim_config.hpp"

namespace sph {

enum class Preset { paper, physical };
std::string_view to_string(Preset);
Preset parse_preset(std::string_view);

// Where a block's lattice sits in its extent, per axis: starting exactly on the min or max end
// (the paper's layouts put particles on the walls), or centred. A partial last layer lands at the
// end away from the y anchor.
enum class Anchor { min, max, center };

struct LatticeBlock {
  glm::dvec3 min{0.0};
  glm::dvec3 max{0.0};
  Anchor anchor[3] = {Anchor::min, Anchor::min, Anchor::min};
  glm::dvec3 velocity{0.0};
  bool operator==(const LatticeBlock&) const = default;
};

struct ExplicitParticle {
  glm::dvec3 position{0.0};
  glm::dvec3 velocity{0.0};
  bool operator==(const ExplicitParticle&) const = default;
};

struct SceneSpec {
  std::string name;
  std::string description;
  int dimension = 2;
  Box box;
  std::int64_t default_particles = 20000;
  std::optional<double> spacing;  // fixed lattice spacing; otherwise derived from N
  std::vector<LatticeBlock> blocks;
  std::vector<ExplicitParticle> particles;
  Overrides overrides;  // checked against override_keys() when read from a file
  bool operator==(const SceneSpec&) const;
};

// A scene made concrete: what backends load.
struct Scene {
  std::string name;
  Preset preset;
  SimConfig config;
  ParticleState initial;
  double spacing;       // lattice spacing used
  double fluid_height;  // highest particle above the floor at t = 0 (sets v_max)
  // Particles the layout placed outside the box, in index order. Only layout=authors does that
  // (the paper programs' fixed lattice beyond N = 20000); every other layout refuses such a
  // state. The blow-up detector counts them apart (metrics.hpp).
  std::vector<std::size_t> started_outside;
  // What a caller should print before running (one sentence each), e.g. how many particles
  // start outside the box.
  std::vector<std::string> warnings;
};

const std::vector<SceneSpec>& builtin_scenes();
const SceneSpec& find_builtin_scene(std::string_view name);  // throws InvalidInput

// A scene by built-in name or, when `name_or_path` names a file (contains '/' or ends in .json),
// from that file.
SceneSpec load_scene(const std::string& name_or_path);
SceneSpec scene_from_json(const nlohmann::json& j);  // throws InvalidInput naming the field
nlohmann::json scene_to_json(const SceneSpec& spec);

// No particle count means the scene's default. Overrides given here (the user's --set keys)
// apply after the scene's own, the program's choices after both. Throws InvalidInput for
// anything that makes no valid simulation.
Scene build_scene(const SceneSpec& spec, Preset preset, std::optional<std::int64_t> particles,
                  const Overrides& extra = {}, const RunChoices& choices = {});

// The lattice spacing at which the scene's blocks hold at least `lattice_particles` particles.
double spacing_for(const SceneSpec& spec, std::int64_t lattice_particles);

}  // namespace sph
