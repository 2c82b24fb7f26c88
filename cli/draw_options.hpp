#pragma once
// How `sph view` and `sph render` draw the particles: colouring field and range, point size and
// shape, image size, background, camera, the box's outline and (in written frames) a colour bar.
// The defaults are the paper's look, 1000 x 1000, black 5-pixel points on light grey (0.92), a 2D
// box seen straight on, with the box's edges drawn (--outline off: the box fills the frame exactly
// as in the paper's frames).
#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "core/backend.hpp"
#include "core/scene.hpp"
#include "core/view.hpp"

namespace sph::cli {

struct DrawOptions {
  std::string color = "none";  // none | speed | density | pressure
  std::string range;           // "lo:hi"; empty: default_field_range
  float point_size = 5.0f;
  bool round = false;
  std::string size = "1000x1000";
  std::string background = "0.92";  // a grey level or r,g,b
  std::string camera = "auto";       // auto | ortho | orbit
  std::string outline = "auto";      // auto (on) | on | off
  std::string color_bar = "on";      // sph render: on (with a coloured field) | off
  OrbitCamera orbit;

  // `frames`: the options of written frames (sph render), which also take --color-bar.
  void add_to(CLI::App& app, bool frames = false);
  // Checks every option (InvalidInput naming the flag) before any work is done.
  void validate() const;

  std::uint32_t width() const;
  std::uint32_t height() const;
  ColorField field() const { return parse_color_field(color); }
  bool orbit_camera(const Scene& scene) const;  // auto: 3D scenes orbit, 2D ones are seen flat
  // The settings for `scene` at this frame size; `state` sets the default range of density and
  // pressure (after a step: they are 0 before the first). With the outline in a flat view the box
  // keeps a margin inside the frame; with a colour bar (frames only) the camera leaves its width.
  DrawSettings settings(const Scene& scene, const ParticleState& state, std::uint32_t width, std::uint32_t height,
                        ColorField field) const;
  // "speed over [0, 4.4]" for the summary lines.
  static std::string describe(const DrawSettings& settings);
  // Whether written frames get a colour bar (draw_color_bar) for these settings.
  bool color_bar_drawn(const DrawSettings& settings) const;

 private:
  bool frames_ = false;
};

// The scene's initial state with the density and pressure its first density pass will compute
// (CPU, cell list), in place of the zeros a state starts with.
ParticleState with_density_and_pressure(const Scene& scene);

}  // namespace sph::cli
