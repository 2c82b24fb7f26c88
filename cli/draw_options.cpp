#include "cli/draw_options.hpp"

#include <cmath>
#include <cstdio>

#include "cli/frame_overlay.hpp"
#include "cli/options.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "core/metrics.hpp"

namespace sph::cli {

namespace {

double parse_number(const std::string& text, const std::string& what) { return parse_decimal(text, what); }

std::array<float, 4> parse_background(const std::string& text) {
  const auto parts = split(text, ',');
  if (parts.size() != 1 && parts.size() != 3)
    throw InvalidInput(cat("--background takes a grey level or r,g,b in [0, 1] (got '", text, "')"));
  std::array<float, 4> c{0, 0, 0, 1};
  for (std::size_t k = 0; k < 3; ++k) {
    const double v = parse_number(parts[parts.size() == 1 ? 0 : k], "--background");
    if (v < 0.0 || v > 1.0) throw InvalidInput(cat("--background values must lie in [0, 1] (got '", text, "')"));
    c[k] = static_cast<float>(v);
  }
  return c;
}

std::array<std::uint32_t, 2> parse_size(const std::string& text) {
  const auto x = text.find('x');
  if (x == std::string::npos) throw InvalidInput(cat("--size takes WIDTHxHEIGHT, e.g. 1000x1000 (got '", text, "')"));
  const auto w = parse_count(text.substr(0, x), "--size width");
  const auto h = parse_count(text.substr(x + 1), "--size height");
  if (w <= 0 || h <= 0 || w > 16384 || h > 16384)
    throw InvalidInput(cat("--size must be between 1x1 and 16384x16384 (got '", text, "')"));
  return {static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h)};
}

std::optional<std::array<float, 2>> parse_range(const std::string& text) {
  if (text.empty()) return std::nullopt;
  const auto colon = text.find(':', 1);  // a leading '-' is a sign, not a separator
  if (colon == std::string::npos) throw InvalidInput(cat("--range takes LOW:HIGH (got '", text, "')"));
  const double lo = parse_number(text.substr(0, colon), "--range"), hi = parse_number(text.substr(colon + 1), "--range");
  if (!(hi != lo)) throw InvalidInput(cat("--range needs two different values (got '", text, "')"));
  // The colour ramp runs from LOW to HIGH: a reversed range would be a mistake, not a mirror.
  if (hi < lo) throw InvalidInput(cat("--range takes LOW:HIGH with LOW below HIGH (got '", text, "')"));
  if (!std::isfinite(static_cast<float>(lo)) || !std::isfinite(static_cast<float>(hi)))
    throw InvalidInput(cat("--range values must fit a float (got '", text, "')"));
  return std::array<float, 2>{static_cast<float>(lo), static_cast<float>(hi)};
}

}  // namespace

void DrawOptions::add_to(CLI::App& app, bool frames) {
  frames_ = frames;
  app.add_option("--color,--colour", color, "colour the particles by none | speed | density | pressure")
      ->capture_default_str();
  app.add_option("--range", range,
                 "LOW:HIGH field values at the colour ramp's ends (default: speed 0 to sqrt(2 g H), density and "
                 "pressure their 2nd to 98th percentile after the first step)");
  app.add_option("--point-size", point_size, "point size in pixels")->capture_default_str()->check(decimal(0.0, 4096.0));
  app.add_flag("--round", round, "round points (discs) instead of the paper's squares");
  app.add_option("--size", size, "image (render) or window (view) size WIDTHxHEIGHT")->capture_default_str();
  app.add_option("--background", background, "background grey level or r,g,b in [0, 1]")->capture_default_str();
  app.add_option("--camera", camera, "auto | ortho (the box seen flat, filling the frame) | orbit (3D)")
      ->capture_default_str();
  app.add_option("--outline", outline,
                 "draw the box's edges: auto (on; a flat view then keeps a 2 % margin) | on | off (the paper's "
                 "frame: the box filling it)")
      ->capture_default_str();
  if (frames)
    app.add_option("--color-bar,--colour-bar", color_bar,
                   "on (a colour bar with the range's ends when particles are coloured by a field) | off")
        ->capture_default_str();
  app.add_option("--yaw", orbit.yaw_deg, "orbit camera: degrees about the vertical axis")
      ->capture_default_str()
      ->check(decimal(-36000.0, 36000.0));
  app.add_option("--pitch", orbit.pitch_deg, "orbit camera: degrees above the horizon")
      ->capture_default_str()
      ->check(decimal(-90.0, 90.0));
  app.add_option("--distance", orbit.distance, "orbit camera: distance in box half-diagonals")
      ->capture_default_str()
      ->check(decimal(1.0, 1000.0));
}

void DrawOptions::validate() const {
  (void)field();
  (void)parse_range(range);
  (void)parse_size(size);
  (void)parse_background(background);
  if (!(point_size > 0.0f) || !std::isfinite(point_size))
    throw InvalidInput(cat("--point-size must be positive (got ", point_size, ")"));
  if (outline != "auto" && outline != "on" && outline != "off")
    throw InvalidInput(cat("--outline takes auto, on or off (got '", outline, "')"));
  if (color_bar != "on" && color_bar != "off")
    throw InvalidInput(cat("--color-bar takes on or off (got '", color_bar, "')"));
  if (camera != "auto" && camera != "ortho" && camera != "orbit")
    throw InvalidInput(cat("unknown camera '", camera, "' (known: auto, ortho, orbit)"));
  if (!std::isfinite(orbit.yaw_deg) || !std::isfinite(orbit.pitch_deg) || !(orbit.distance > 1.0))
    throw InvalidInput("--yaw and --pitch must be finite and --distance above 1 (half-diagonals)");
}

std::uint32_t DrawOptions::width() const { return parse_size(size)[0]; }
std::uint32_t DrawOptions::height() const { return parse_size(size)[1]; }

bool DrawOptions::orbit_camera(const Scene& scene) const {
  return camera == "orbit" || (camera == "auto" && scene.config->dimension == 3);
}

DrawSettings DrawOptions::settings(const Scene& scene, const ParticleState& state, std::uint32_t w, std::uint32_t h,
                                   ColorField f) const {
  DrawSettings s;
  s.width = w;
  s.height = h;
  s.point_size = point_size;
  s.round_points = round;
  const auto bg = parse_background(background);
  std::copy(bg.begin(), bg.end(), s.background);
  s.field = f;
  s.box_outline = outline != "off";
  const auto given = f == field() ? parse_range(range) : std::nullopt;
  const auto r = given ? *given : default_field_range(f, scene.config.params(), scene.fluid_height, state);
  s.range[0] = r[0];
  s.range[1] = r[1];
  const bool orbit_view_used = orbit_camera(scene);
  const Insets in = frame_insets(s, color_bar_drawn(s), s.box_outline && !orbit_view_used);
  const std::uint32_t iw = inner_width(w, in), ih = inner_height(h, in);
  set_view_projection(s, into_region(orbit_view_used ? orbit_view(scene.config->box, orbit, iw, ih)
                                                     : ortho_box_view(scene.config->box, iw, ih),
                                     in, w, h));
  return s;
}

bool DrawOptions::color_bar_drawn(const DrawSettings& s) const {
  return frames_ && color_bar == "on" && s.field != ColorField::none;
}

ParticleState with_density_and_pressure(const Scene& scene) {
  ParticleState s = scene.initial;
  s.density = density_at_positions(scene.config, s);
  const SimParams& p = scene.config.params();
  s.pressure.resize(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double pressure = p.stiffness * (s.density[i] - p.rest_density);
    s.pressure[i] = p.clamp_pressure ? std::max(pressure, 0.0) : pressure;
  }
  return s;
}

std::string DrawOptions::describe(const DrawSettings& s) {
  if (s.field == ColorField::none) return "uniform colour";
  char text[96];
  std::snprintf(text, sizeof(text), " over [%.4g, %.4g]", static_cast<double>(s.range[0]),
                static_cast<double>(s.range[1]));
  return cat(to_string(s.field), text);
}

}  // namespace sph::cli
