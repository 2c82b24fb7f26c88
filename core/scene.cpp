#include "core/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cctype>
#include <fstream>
#include <sstream>
#include <initializer_list>
#include <limits>
#include <string_view>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/json_input.hpp"
#include "core/presets.hpp"

namespace sph {

using nlohmann::json;

std::string_view to_string(Preset p) { return p == Preset::paper ? "paper" : "physical"; }

Preset parse_preset(std::string_view s) {
  if (s == "paper") return Preset::paper;
  if (s == "physical") return Preset::physical;
  throw InvalidInput(cat("unknown preset '", text_excerpt(s), "' (known: paper, physical)"));
}

bool SceneSpec::operator==(const SceneSpec&) const = default;

namespace {

LatticeBlock block(glm::dvec3 lo, glm::dvec3 hi, Anchor ax, Anchor ay, Anchor az = Anchor::min) {
  LatticeBlock b;
  b.min = lo;
  b.max = hi;
  b.anchor[0] = ax;
  b.anchor[1] = ay;
  b.anchor[2] = az;
  return b;
}

std::vector<SceneSpec> make_builtin_scenes() {
  std::vector<SceneSpec> s;
  const Box box2{{-1, -1, 0}, {1, 1, 0}};
  const Box box3{{-1, -1, -1}, {1, 1, 1}};
  {
    SceneSpec d;
    d.name = "dam_break";
    d.description =
        "Paper test case 2: a column filling the left half of the box, floor to top "
        "(100 x 200 at N = 20000, spacing 0.01)";
    d.box = box2;
    d.blocks = {block({-1, -1, 0}, {0, 1, 0}, Anchor::min, Anchor::min)};
    s.push_back(d);
  }
  {
    SceneSpec d;
    d.name = "cube_drop";
    d.description =
        "Paper test case 1: a 1.25 x 1.6 block touching the top wall, 0.41 above the floor "
        "(125 x 160 at N = 20000)";
    d.box = box2;
    d.blocks = {block({-0.625, -0.6, 0}, {0.625, 1, 0}, Anchor::min, Anchor::max)};
    s.push_back(d);
  }
  {
    SceneSpec d;
    d.name = "hydrostatic";
    d.description = "A resting column filling the box's width to half its height (validation)";
    d.box = box2;
    d.blocks = {block({-1, -1, 0}, {1, 0, 0}, Anchor::center, Anchor::center)};
    s.push_back(d);
  }
  {
    SceneSpec d;
    d.name = "martin_moyce";
    d.description =
        "Martin & Moyce (1952) dam break: a column a = 1 m wide and 2a high against the left "
        "wall of a 5a long tank (validation)";
    d.box = {{0, 0, 0}, {5, 2.5, 0}};
    d.blocks = {block({0, 0, 0}, {1, 2, 0}, Anchor::center, Anchor::center)};
    s.push_back(d);
  }
  {
    SceneSpec d;
    d.name = "dam_break_3d";
    d.description = "3D dam break: a column filling the x < 0 half of the cube box, floor to top";
    d.dimension = 3;
    d.default_particles = 100000;
    d.box = box3;
    d.blocks = {block({-1, -1, -1}, {0, 1, 1}, Anchor::min, Anchor::min, Anchor::min)};
    s.push_back(d);
  }
  {
    SceneSpec d;
    d.name = "cube_drop_3d";
    d.description = "3D cube drop: a 1.25 x 1.6 x 1.25 block touching the top wall";
    d.dimension = 3;
    d.default_particles = 100000;
    d.box = box3;
    d.blocks = {block({-0.625, -0.6, -0.625}, {0.625, 1, 0.625}, Anchor::center, Anchor::max,
                      Anchor::center)};
    s.push_back(d);
  }
  {
    SceneSpec d;
    d.name = "hydrostatic_3d";
    d.description = "A resting 3D column filling a 1 x 2 x 1 box's footprint to half its height";
    d.dimension = 3;
    d.box = {{-0.5, -1, -0.5}, {0.5, 1, 0.5}};
    d.blocks = {block({-0.5, -1, -0.5}, {0.5, 0, 0.5}, Anchor::center, Anchor::center,
                      Anchor::center)};
    s.push_back(d);
  }
  return s;
}

// ---- lattice generation -------------------------------------------------------------------

std::int64_t axis_count(double extent, double dx) {
  return static_cast<std::int64_t>(std::floor(extent / dx + 1e-9)) + (extent <= 0.0 ? 1 : 0);
}

struct BlockCounts {
  std::int64_t n[3] = {1, 1, 1};
  std::int64_t total() const { return n[0] * n[1] * n[2]; }
};

BlockCounts counts(const LatticeBlock& b, int dim, double dx) {
  BlockCounts c;
  for (int a = 0; a < dim; ++a) c.n[a] = std::max<std::int64_t>(1, axis_count(b.max[a] - b.min[a], dx));
  return c;
}

std::int64_t capacity(const SceneSpec& s, double dx) {
  std::int64_t total = 0;
  for (const auto& b : s.blocks) total += counts(b, s.dimension, dx).total();
  return total;
}

// `inset` moves a block face that lies on a box wall half a spacing into the block (mirror
// walls, see build_scene).
double coordinate(const LatticeBlock& b, int axis, std::int64_t i, std::int64_t n, double dx, const Box* inset) {
  switch (b.anchor[axis]) {
    case Anchor::min:
      return b.min[axis] + (inset && b.min[axis] <= inset->min[axis] ? 0.5 * dx : 0.0) + static_cast<double>(i) * dx;
    case Anchor::max:
      return b.max[axis] - (inset && b.max[axis] >= inset->max[axis] ? 0.5 * dx : 0.0) - static_cast<double>(i) * dx;
    case Anchor::center:
      break;
  }
  const double used = static_cast<double>(n - 1) * dx;
  return b.min[axis] + 0.5 * (b.max[axis] - b.min[axis] - used) + static_cast<double>(i) * dx;
}

// Through a volatile float: GCC 12.2 (Debian 12) at -O2 and -O3 vectorises short loops of
// x = (double)(float)x, such as the three components of a glm vector, and drops the round trip
// from all but the last element, so without it positions and gravity were not float values.
double as_float(double v) {
  volatile float f = static_cast<float>(v);
  return static_cast<double>(f);
}

// A value the kernels will see as a float, refused when float cannot hold it: it would become
// infinity (or 0 for a positive parameter), and the error would then quote that instead of the
// number given.
double as_float_checked(double v, std::string_view what, bool positive = false) {
  const double f = as_float(v);
  if (std::isfinite(v) && !std::isfinite(f))
    throw InvalidInput(cat(what, " = ", v, " is beyond the range of float, the kernels' type (at most ",
                           static_cast<double>(std::numeric_limits<float>::max()), ")"));
  if (positive && v > 0.0 && f == 0.0)
    throw InvalidInput(cat(what, " = ", v, " is below the smallest positive float, the kernels' type (",
                           static_cast<double>(std::numeric_limits<float>::denorm_min()), ")"));
  return f;
}

// ---- the paper programs' own lattice (layout=authors) --------------------------------------

// Their initialisation loop for their two test cases: particle i sits in column i mod `columns`
// and row i / `columns` of a lattice of spacing 2r (r = 0.005, their particle radius); its
// position is x0 + r*2*column and y0 + r*2*row (dam break: rows from the floor upwards) or
// y0 - r*2*row (cube drop: rows from the top wall downwards), every operation in float. The
// particle count only sets how many rows are filled, so past 20000 particles rows lie outside
// the box.
struct AuthorsLattice {
  const char* scene;  // the built-in scene whose geometry this fills
  float x0, y0;
  bool rows_down;
  std::int64_t columns;
  const char* beyond;  // where rows past the box lie
};

constexpr AuthorsLattice kAuthorsLattices[] = {
    {"dam_break", -1.0f, -1.0f, false, 100, "above the top wall"},
    {"cube_drop", -0.625f, 1.0f, true, 125, "below the floor"},
};

constexpr double kAuthorsSpacing = 0.01;  // 2r: their spacing at every particle count

glm::dvec3 authors_position(const AuthorsLattice& a, std::int64_t i) {
  constexpr float r = 0.005f;
  const auto column = static_cast<float>(i % a.columns);
  const auto row = static_cast<float>(i / a.columns);  // exact: rows stay far below 2^24
  // Each product is stored as a float before its sum, so that no compiler fuses the multiply
  // and the add into one rounding: the authors' build rounded both.
  volatile float dx = r * 2 * column;
  volatile float dy = r * 2 * row;
  const float x = a.x0 + dx;
  const float y = a.rows_down ? a.y0 - dy : a.y0 + dy;
  return {static_cast<double>(x), static_cast<double>(y), 0.0};
}

// The paper scene `s` has the geometry of (any name: a scene file copied from a built-in one
// counts), for the paper preset; InvalidInput otherwise.
const AuthorsLattice& authors_lattice(const SceneSpec& s, Preset preset, const OverrideValues& overrides) {
  if (preset != Preset::paper)
    throw InvalidInput("layout=authors is the paper programs' own lattice, with their constants: it needs "
                       "--preset paper");
  if (overrides.hydrostatic_start.value_or(false))
    throw InvalidInput("layout=authors starts from the paper programs' positions; hydrostatic_start would move them");
  for (const auto& a : kAuthorsLattices) {
    const SceneSpec& paper = find_builtin_scene(a.scene);
    if (s.dimension == paper.dimension && s.box == paper.box && s.blocks == paper.blocks && s.particles.empty() &&
        !s.spacing)
      return a;
  }
  throw InvalidInput(cat("layout=authors is the paper programs' own lattice of their two scenes, dam_break and "
                         "cube_drop; scene '", s.name, "' is neither (use layout=scaled)"));
}

// ---- JSON ---------------------------------------------------------------------------------

[[noreturn]] void field_error(const std::string& field, const std::string& what) {
  throw InvalidInput(cat("scene field '", field, "': ", what));
}

// `j` must be an object whose keys are all in `known`: a misspelt key is an error, not a default.
void require_object(const json& j, const std::string& field, std::initializer_list<std::string_view> known) {
  if (!j.is_object()) field_error(field, cat("expected an object, got ", json_excerpt(j)));
  for (const auto& item : j.items())
    if (std::find(known.begin(), known.end(), item.key()) == known.end())
      field_error(field.empty() ? item.key() : field + "." + item.key(), "unknown field");
}

const json& member(const json& j, const std::string& parent, const char* key) {
  if (!j.contains(key)) field_error(parent.empty() ? key : parent + "." + key, "missing");
  return j.at(key);
}

double finite_number(const json& j, const std::string& field) {
  if (!j.is_number()) field_error(field, cat("expected a number, got ", json_excerpt(j)));
  const double v = j.get<double>();
  if (!std::isfinite(v)) field_error(field, "not finite");
  return v;
}

glm::dvec3 vector_of(const json& j, int dim, const std::string& field) {
  if (!j.is_array() || static_cast<int>(j.size()) != dim)
    field_error(field, cat("expected ", dim, " numbers, got ", json_excerpt(j)));
  glm::dvec3 v(0.0);
  for (int a = 0; a < dim; ++a)
    v[a] = finite_number(j[static_cast<std::size_t>(a)], cat(field, "[", a, "]"));
  return v;
}

json vector_json(const glm::dvec3& v, int dim) {
  json j = json::array();
  for (int a = 0; a < dim; ++a) j.push_back(v[a]);
  return j;
}

const char* anchor_name(Anchor a) {
  return a == Anchor::min ? "min" : a == Anchor::max ? "max" : "center";
}

Anchor parse_anchor(const json& j, const std::string& field) {
  if (j == "min") return Anchor::min;
  if (j == "max") return Anchor::max;
  if (j == "center") return Anchor::center;
  field_error(field, cat("expected \"min\", \"max\" or \"center\", got ", json_excerpt(j)));
}

// nlohmann's message without its "[json.exception.parse_error.101] " prefix.
std::string json_error_text(const json::exception& e) {
  std::string what = e.what();
  if (what.starts_with("[json.exception.")) {
    if (const auto end = what.find("] "); end != std::string::npos) what.erase(0, end + 2);
  }
  return what;
}

// JSON has no NaN or infinity; when the parser stopped on such a word, say so.
std::string non_finite_hint(const std::string& text, std::size_t byte) {
  if (byte == 0 || byte > text.size()) return "";
  auto alpha = [&](std::size_t i) { return std::isalpha(static_cast<unsigned char>(text[i])) != 0; };
  std::size_t begin = byte - 1, end = byte - 1;
  while (begin > 0 && alpha(begin - 1)) --begin;
  while (end < text.size() && alpha(end)) ++end;
  const std::string word = lower(text.substr(begin, end - begin));
  if (word == "nan" || word == "inf" || word == "infinity")
    return " (JSON has no NaN or infinity: every value must be a finite number)";
  return "";
}

}  // namespace

const std::vector<SceneSpec>& builtin_scenes() {
  static const std::vector<SceneSpec> scenes = make_builtin_scenes();
  return scenes;
}

const SceneSpec& find_builtin_scene(std::string_view name) {
  std::string known;
  for (const auto& s : builtin_scenes()) {
    if (s.name == name) return s;
    known += known.empty() ? "" : ", ";
    known += s.name;
  }
  throw InvalidInput(cat("unknown scene '", text_excerpt(name), "' (known: ", known, "; or a path to a .json scene file)"));
}

SceneSpec scene_from_json(const json& j) {
  if (!j.is_object()) throw InvalidInput("scene file: expected a JSON object at the top level");
  require_object(j, "", {"name", "description", "dimension", "box", "default_particles", "spacing", "blocks",
                         "particles", "overrides"});
  SceneSpec s;
  const json& name = member(j, "", "name");
  if (!name.is_string() || name.get<std::string>().empty()) field_error("name", "expected a non-empty string");
  s.name = name.get<std::string>();
  if (j.contains("description")) {
    if (!j["description"].is_string()) field_error("description", "expected a string");
    s.description = j["description"].get<std::string>();
  }
  const json& dim = member(j, "", "dimension");
  if (dim != 2 && dim != 3) field_error("dimension", cat("expected 2 or 3, got ", json_excerpt(dim)));
  s.dimension = dim.get<int>();
  const json& box = member(j, "", "box");
  require_object(box, "box", {"min", "max"});
  s.box.min = vector_of(member(box, "box", "min"), s.dimension, "box.min");
  s.box.max = vector_of(member(box, "box", "max"), s.dimension, "box.max");
  for (int a = 0; a < s.dimension; ++a)
    if (!(s.box.max[a] > s.box.min[a])) field_error("box", "max must exceed min on every axis");
  if (s.dimension == 2) s.box.min.z = s.box.max.z = 0.0;
  if (j.contains("default_particles")) {
    const json& n = j["default_particles"];
    if (!n.is_number_integer() || n.get<std::int64_t>() <= 0)
      field_error("default_particles", cat("expected a positive integer, got ", json_excerpt(n)));
    s.default_particles = n.get<std::int64_t>();
  }
  if (j.contains("spacing")) {
    const double dx = finite_number(j["spacing"], "spacing");
    if (!(dx > 0.0)) field_error("spacing", "must be positive");
    s.spacing = dx;
  }
  if (j.contains("blocks")) {
    const json& blocks = j["blocks"];
    if (!blocks.is_array()) field_error("blocks", "expected an array");
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      const std::string f = cat("blocks[", i, "]");
      require_object(blocks[i], f, {"min", "max", "anchor", "velocity"});
      LatticeBlock b;
      b.min = vector_of(member(blocks[i], f, "min"), s.dimension, f + ".min");
      b.max = vector_of(member(blocks[i], f, "max"), s.dimension, f + ".max");
      for (int a = 0; a < s.dimension; ++a)
        if (b.max[a] < b.min[a]) field_error(f, "max must not be below min");
      if (blocks[i].contains("anchor")) {
        const json& an = blocks[i]["anchor"];
        if (!an.is_array() || static_cast<int>(an.size()) != s.dimension)
          field_error(f + ".anchor", cat("expected ", s.dimension, " of \"min\"/\"max\"/\"center\""));
        for (int a = 0; a < s.dimension; ++a)
          b.anchor[a] = parse_anchor(an[static_cast<std::size_t>(a)], cat(f, ".anchor[", a, "]"));
      }
      if (blocks[i].contains("velocity"))
        b.velocity = vector_of(blocks[i]["velocity"], s.dimension, f + ".velocity");
      s.blocks.push_back(b);
    }
  }
  if (j.contains("particles")) {
    const json& ps = j["particles"];
    if (!ps.is_array()) field_error("particles", "expected an array");
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const std::string f = cat("particles[", i, "]");
      require_object(ps[i], f, {"position", "velocity"});
      ExplicitParticle p;
      p.position = vector_of(member(ps[i], f, "position"), s.dimension, f + ".position");
      if (ps[i].contains("velocity"))
        p.velocity = vector_of(ps[i]["velocity"], s.dimension, f + ".velocity");
      s.particles.push_back(p);
    }
  }
  if (s.blocks.empty() && s.particles.empty())
    field_error("blocks", "a scene needs at least one block or one explicit particle");
  if (j.contains("overrides")) {
    const json& o = j["overrides"];
    if (!o.is_object()) field_error("overrides", "expected an object");
    for (const auto& [given, value] : o.items()) {
      const std::string key = canonical_override_key(given);
      if (!find_override_key(key)) field_error("overrides." + given, "unknown parameter (see `sph scenes`)");
      if (value.is_number() && !std::isfinite(value.get<double>()))
        field_error("overrides." + given, "not finite");
      if (s.overrides.count(key))
        field_error("overrides." + given, "given twice (neighbour and neighbor are one key)");
      s.overrides[key] = value;
    }
  }
  return s;
}

json scene_to_json(const SceneSpec& s) {
  json j;
  j["name"] = s.name;
  if (!s.description.empty()) j["description"] = s.description;
  j["dimension"] = s.dimension;
  j["box"] = {{"min", vector_json(s.box.min, s.dimension)}, {"max", vector_json(s.box.max, s.dimension)}};
  j["default_particles"] = s.default_particles;
  if (s.spacing) j["spacing"] = *s.spacing;
  if (!s.blocks.empty()) {
    json blocks = json::array();
    for (const auto& b : s.blocks) {
      json anchors = json::array();
      for (int a = 0; a < s.dimension; ++a) anchors.push_back(anchor_name(b.anchor[a]));
      blocks.push_back({{"min", vector_json(b.min, s.dimension)},
                        {"max", vector_json(b.max, s.dimension)},
                        {"anchor", anchors},
                        {"velocity", vector_json(b.velocity, s.dimension)}});
    }
    j["blocks"] = blocks;
  }
  if (!s.particles.empty()) {
    json ps = json::array();
    for (const auto& p : s.particles)
      ps.push_back({{"position", vector_json(p.position, s.dimension)},
                    {"velocity", vector_json(p.velocity, s.dimension)}});
    j["particles"] = ps;
  }
  if (!s.overrides.empty()) j["overrides"] = json(s.overrides);
  return j;
}

SceneSpec load_scene(const std::string& name_or_path) {
  const bool is_path = name_or_path.find('/') != std::string::npos ||
                       name_or_path.ends_with(".json");
  if (!is_path) return find_builtin_scene(name_or_path);
  // A regular file of bounded size (a device or a FIFO would never end), nesting bounded, no key
  // twice (json_input.hpp).
  const std::string text = read_input_file(name_or_path, "scene file");
  json j;
  try {
    j = parse_json_text(text);
  } catch (const json::parse_error& e) {
    throw InvalidInput(cat("scene file '", name_or_path, "' is not valid JSON: ", json_error_text(e),
                           non_finite_hint(text, e.byte)));
  } catch (const json::exception& e) {  // number overflow such as 1e999
    throw InvalidInput(cat("scene file '", name_or_path, "' is not valid JSON: ", json_error_text(e),
                           " (every number must be finite)"));
  } catch (const JsonRuleError& e) {
    throw InvalidInput(cat("scene file '", name_or_path, "' is refused: ", e.what()));
  }
  try {
    return scene_from_json(j);
  } catch (const InvalidInput& e) {
    throw InvalidInput(cat("scene file '", name_or_path, "': ", e.what()));
  }
}

double spacing_for(const SceneSpec& s, std::int64_t n) {
  if (s.blocks.empty()) throw InvalidInput(cat("scene '", s.name, "' has no lattice blocks"));
  double volume = 0.0;
  for (const auto& b : s.blocks) {
    double v = 1.0;
    for (int a = 0; a < s.dimension; ++a) v *= std::max(b.max[a] - b.min[a], 0.0);
    volume += v;
  }
  if (volume <= 0.0) throw InvalidInput(cat("scene '", s.name, "' has blocks of zero volume"));
  const double dx0 = std::pow(volume / static_cast<double>(n), 1.0 / s.dimension);
  if (capacity(s, dx0) >= n) return dx0;  // exact fits such as the paper's 0.01 at N = 20000
  double lo = dx0 * 1e-3, hi = dx0;     // capacity(lo) >= n > capacity(hi)
  if (capacity(s, lo) < n) throw InvalidInput(cat("scene '", s.name, "' cannot hold ", n, " particles"));
  for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (capacity(s, mid) >= n ? lo : hi) = mid;
  }
  return lo;
}

Scene build_scene(const SceneSpec& s, Preset preset, std::optional<std::int64_t> requested,
                  const Overrides& extra, const RunChoices& choices) {
  const auto n_explicit = static_cast<std::int64_t>(s.particles.size());
  std::int64_t n = requested.value_or(s.default_particles);
  check_particle_count(n);  // SimConfig's rule, before anything is allocated for n particles
  if (s.blocks.empty()) {
    if (requested && *requested != n_explicit)
      throw InvalidInput(cat("scene '", s.name, "' is a fixed list of ", n_explicit,
                             " particles; a particle count of ", *requested, " does not apply"));
    n = n_explicit;
  }
  const std::int64_t n_lattice = n - n_explicit;
  if (!s.blocks.empty() && n_lattice <= 0)
    throw InvalidInput(cat("scene '", s.name, "' has ", n_explicit,
                           " explicit particles; the particle count must exceed that"));

  // The scene's overrides, the user's over them, each read by its key's row; the program's own
  // choices last.
  Overrides given = s.overrides;
  for (const auto& [k, v] : extra) given[k] = v;
  OverrideValues overrides = read_overrides(given, s.dimension);
  if (choices.neighbor) overrides.neighbor = choices.neighbor;
  if (choices.workgroup_size) overrides.workgroup_size = choices.workgroup_size;

  const Layout layout = overrides.layout.value_or(Layout::scaled);
  const AuthorsLattice* authors = layout == Layout::authors ? &authors_lattice(s, preset, overrides) : nullptr;

  double dx;
  if (authors) {
    dx = kAuthorsSpacing;
  } else if (s.spacing) {
    dx = *s.spacing;
    if (!s.blocks.empty() && capacity(s, dx) < n_lattice)
      throw InvalidInput(cat("scene '", s.name, "' holds ", capacity(s, dx), " lattice particles at spacing ",
                             dx, ", fewer than the ", n_lattice, " asked for"));
  } else if (!s.blocks.empty()) {
    dx = spacing_for(s, n_lattice);
  } else if (overrides.h) {
    dx = *overrides.h / 2.0;  // positive: the key's row refuses anything else
  } else {
    throw InvalidInput(cat("scene '", s.name, "' lists particles but gives neither 'spacing' nor an 'h' override"));
  }

  // Under mirror walls a particle on a wall coincides with its own image (a degenerate state
  // whose sideways forces cancel to rounding), and a particle stands for a cell dx wide: so a
  // block face on a wall starts half a spacing inside, and the particles' cells tile the block.
  // The paper's layouts (its one-wall rule) and clamped walls keep particles on the walls.
  const bool inset_walls = insets_walls(wall_model_for(preset, overrides));
  const Box* inset = inset_walls ? &s.box : nullptr;
  ParticleState st;
  st.dimension = s.dimension;
  st.resize(static_cast<std::size_t>(n));
  std::size_t k = 0;
  std::int64_t remaining = authors ? 0 : n_lattice;
  for (; authors && k < static_cast<std::size_t>(n); ++k)
    st.position[k] = authors_position(*authors, static_cast<std::int64_t>(k));
  for (const auto& b : s.blocks) {
    const BlockCounts c = counts(b, s.dimension, dx);
    // x fastest, then z, then y, so that a partial last layer is the one farthest from the
    // block's y anchor.
    for (std::int64_t iy = 0; iy < c.n[1] && remaining > 0; ++iy)
      for (std::int64_t iz = 0; iz < c.n[2] && remaining > 0; ++iz)
        for (std::int64_t ix = 0; ix < c.n[0] && remaining > 0; ++ix, --remaining, ++k) {
          glm::dvec3 p(coordinate(b, 0, ix, c.n[0], dx, inset), coordinate(b, 1, iy, c.n[1], dx, inset), 0.0);
          if (s.dimension == 3) p.z = coordinate(b, 2, iz, c.n[2], dx, inset);
          st.position[k] = p;
          st.velocity[k] = b.velocity;
        }
  }
  for (const auto& p : s.particles) {
    st.position[k] = p.position;
    st.velocity[k] = p.velocity;
    ++k;
  }
  // Every backend starts from the identical state: positions and velocities exactly
  // representable in float.
  double max_speed = 0.0;
  for (std::size_t i = 0; i < st.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      st.position[i][a] = as_float_checked(st.position[i][a], "a particle position");
      st.velocity[i][a] = as_float_checked(st.velocity[i][a], "a particle velocity");
    }
    max_speed = std::max(max_speed, glm::length(st.velocity[i]));
  }

  Box box = s.box;
  if (s.dimension == 2) box.min.z = box.max.z = 0.0;
  for (int a = 0; a < 3; ++a) {
    box.min[a] = as_float_checked(box.min[a], "box minimum");
    box.max[a] = as_float_checked(box.max[a], "box maximum");
  }
  // Outside the box is an error, except for the authors' lattice beyond their N, which is kept
  // as they run it and counted.
  std::vector<std::size_t> outside;
  for (std::size_t i = 0; i < st.size(); ++i)
    for (int a = 0; a < s.dimension; ++a)
      if (!(st.position[i][a] >= box.min[a] && st.position[i][a] <= box.max[a])) {
        if (!authors)
          throw InvalidInput(cat("scene '", s.name, "': particle ", i, " at ", "xyz"[a], " = ",
                                 st.position[i][a], " lies outside the box [", box.min[a], ", ",
                                 box.max[a], "]"));
        outside.push_back(i);
        break;
      }
  std::vector<std::string> warnings;
  if (!outside.empty())
    warnings.push_back(cat("layout=authors: ", outside.size(), " of ", n, " particles start outside the box (",
                           authors->beyond, "), as in the paper's programs at this count; they are kept, and "
                           "the blow-up detector counts them apart"));

  // The fluid's height: the highest particle inside the box.
  double top = box.min.y;
  for (std::size_t i = 0, o = 0; i < st.size(); ++i) {
    if (o < outside.size() && outside[o] == i) {
      ++o;
      continue;
    }
    top = std::max(top, st.position[i].y);
  }
  PresetInputs in{s.dimension, dx, top - box.min.y, max_speed, box, n};
  SimParams p = make_params(preset, in, overrides);
  // A column at rest in equilibrium from its first step (override hydrostatic_start): the
  // lattice starts at rest density, so without this its pressure starts at zero and the column
  // first falls, then rings until the viscosity damps it (kinetic energy 11 J after 300 steps
  // against 0.02 J with this, N = 800: tests/core_scenes_test.cpp). Each lattice particle's height above the floor is mapped
  // from the fluid mass below it, m (its height in the incompressible lattice), to where the
  // equation of state p = k (rho - rho0) puts it under the weight of the fluid above:
  // rho(m) = rho0 (1 + g (H - m) / k), dy/dm = rho0 / rho, so
  // y(m) = (k / g) ln[(1 + g H / k) / (1 + g (H - m) / k)], H the lattice's top surface.
  // The continuity density is state: it starts at rest density (the lattice's summed density
  // in the interior, where the summation model also starts), the free surface included.
  if (p.continuity()) std::fill(st.density.begin(), st.density.end(), p.rest_density);
  if (overrides.hydrostatic_start.value_or(false) && n_lattice > 0) {
    const double g = -p.gravity.y;
    if (!(g > 0.0) || p.gravity.x != 0.0 || p.gravity.z != 0.0)
      throw InvalidInput("hydrostatic_start needs gravity straight down (along -y)");
    if (!(p.stiffness > 0.0)) throw InvalidInput("hydrostatic_start needs a stiffness above 0");
    const double stiff = p.stiffness, floor = box.min.y;
    double surface = floor;
    for (std::int64_t i = 0; i < n_lattice; ++i) surface = std::max(surface, st.position[static_cast<std::size_t>(i)].y);
    const double H = surface + 0.5 * dx - floor;
    for (std::int64_t i = 0; i < n_lattice; ++i) {
      double& y = st.position[static_cast<std::size_t>(i)].y;
      const double m = y - floor;
      y = as_float(floor + (stiff / g) * std::log((1.0 + g * H / stiff) / (1.0 + g * (H - m) / stiff)));
      // The continuity density starts at the same rho(m), so that m / rho is the particle's
      // share of the compressed volume.
      if (p.continuity()) st.density[static_cast<std::size_t>(i)] = p.rest_density * (1.0 + g * (H - m) / stiff);
    }
  }
  // The gate stands against the column (the first block) unless placed elsewhere.
  if (p.has_gate() && !overrides.gate_x) {
    if (s.blocks.empty()) throw InvalidInput(cat("scene '", s.name, "' has no block for the gate to hold; give gate_x"));
    p.gate_x = s.blocks.front().max.x;
  }
  // Parameters exactly representable in float too, so the CPU reference and the GPU kernels
  // use the same numbers.
  p.h = as_float_checked(p.h, "smoothing length h", true);
  p.mass = as_float_checked(p.mass, "particle mass", true);
  p.rest_density = as_float_checked(p.rest_density, "rest density", true);
  p.stiffness = as_float_checked(p.stiffness, "stiffness");
  p.viscosity = as_float_checked(p.viscosity, "viscosity");
  p.dt = as_float_checked(p.dt, "time step dt", true);
  p.wall_damping = as_float_checked(p.wall_damping, "wall damping");
  p.gate_x = as_float_checked(p.gate_x, "gate position");
  p.gate_speed = as_float_checked(p.gate_speed, "gate speed");
  p.gravity_ramp = as_float_checked(p.gravity_ramp, "gravity_ramp", true);
  p.velocity_damping = as_float_checked(p.velocity_damping, "velocity_damping", true);
  p.delta = as_float_checked(p.delta, "delta-SPH coefficient");
  for (auto& rho : st.density) rho = as_float_checked(rho, "a particle density", true);
  for (int a = 0; a < 3; ++a) p.gravity[a] = as_float_checked(p.gravity[a], "gravity");
  return Scene{s.name, preset, SimConfig(p), std::move(st), dx, top - box.min.y, std::move(outside),
               std::move(warnings)};
}

}  // namespace sph
