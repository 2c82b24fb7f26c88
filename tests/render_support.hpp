#pragma once
// Helpers of the rendering tests: states with particles at chosen places, an independent CPU
// rasteriser of the points (the expectation a renderer's image is compared with), and pixel
// comparisons.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "core/backend.hpp"
#include "core/format.hpp"
#include "core/scene.hpp"
#include "core/sim_config.hpp"
#include "core/view.hpp"
#include "tests/support.hpp"

namespace sph::test {

// A valid configuration whose initial state is replaced by these particles (at rest unless
// velocities are given). Nothing steps: the tests draw the state as loaded.
// The parameters (h, dt, ...) are a 1000-particle scene's: a scene built for a handful of
// particles would get a smoothing length as large as the box.
inline Scene state_with(const std::vector<glm::dvec3>& positions, int dimension = 2,
                        const std::vector<glm::dvec3>& velocities = {}) {
  const Scene base = scene(dimension == 2 ? "dam_break" : "dam_break_3d",
                           dimension == 2 ? Preset::paper : Preset::physical, 1000);
  SimParams p = base.config.params();
  p.particles = static_cast<std::int64_t>(positions.size());
  Scene s{base.name, base.preset, SimConfig(p), base.initial, base.spacing, base.fluid_height, {}, {}};
  s.initial.resize(positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    s.initial.position[i] = positions[i];
    s.initial.velocity[i] = i < velocities.size() ? velocities[i] : glm::dvec3(0.0);
  }
  return s;
}

// World x, y of the centre of pixel (i, j) (j counted from the top) under the identity view.
inline glm::dvec3 pixel_centre(double i, double j, std::uint32_t width, std::uint32_t height) {
  return {2.0 * (i + 0.5) / width - 1.0, 1.0 - 2.0 * (j + 0.5) / height, 0.0};
}

inline std::uint8_t unorm8(float v) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

struct Rgba {
  std::uint8_t r = 0, g = 0, b = 0, a = 0;
};
inline Rgba rgba(const float (&c)[4]) { return {unorm8(c[0]), unorm8(c[1]), unorm8(c[2]), unorm8(c[3])}; }
inline Rgba rgb(const std::array<float, 3>& c) { return {unorm8(c[0]), unorm8(c[1]), unorm8(c[2]), 255}; }

inline Rgba pixel(const Image& image, std::uint32_t x, std::uint32_t y) {
  const std::uint8_t* p = image.rgba.data() + (std::size_t{y} * image.width + x) * 4;
  return {p[0], p[1], p[2], p[3]};
}

inline int channel_distance(const Rgba& a, const Rgba& b) {
  return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b), std::abs(a.a - b.a)});
}

inline std::string describe(const Rgba& c) {
  return cat("(", int{c.r}, ", ", int{c.g}, ", ", int{c.b}, ", ", int{c.a}, ")");
}

// The points as the APIs' rules draw them, computed on the CPU: a square point of side s centred
// on the projected position covers the pixels whose centres lie inside it; a round point also
// needs the centre within the inscribed disc. Later particles overwrite earlier ones where the
// depth test (less or equal) lets them. `colors[i]` per particle.
//
// Rasterisers snap vertex positions to a sub-pixel grid (lavapipe and llvmpipe: 1/256 pixel) and
// break ties on a point's edge by their own rules, so a pixel whose centre lies within `margin`
// pixels of a point's edge, or the whole point when its centre is that close to the edge of the
// view (clipped or not), may legitimately go either way: `ambiguous` marks those pixels.
struct ReferenceImage {
  Image image;
  std::vector<bool> ambiguous;  // per pixel, row by row from the top
  std::size_t ambiguous_count() const { return static_cast<std::size_t>(std::count(ambiguous.begin(), ambiguous.end(), true)); }
};

inline ReferenceImage reference_points(const DrawSettings& s, const ParticleState& state,
                                       const std::vector<Rgba>& colors, double margin = 1.0 / 64.0) {
  ReferenceImage ref;
  Image& out = ref.image;
  out.width = s.width;
  out.height = s.height;
  out.rgba.resize(std::size_t{s.width} * s.height * 4);
  ref.ambiguous.assign(std::size_t{s.width} * s.height, false);
  std::vector<double> depth(std::size_t{s.width} * s.height, 1.0);
  const Rgba bg = rgba(s.background);
  for (std::size_t p = 0; p < depth.size(); ++p) {
    out.rgba[4 * p] = bg.r, out.rgba[4 * p + 1] = bg.g, out.rgba[4 * p + 2] = bg.b, out.rgba[4 * p + 3] = bg.a;
  }
  const glm::mat4 m = view_projection(s);
  const double half = static_cast<double>(s.point_size) / 2.0;
  for (std::size_t i = 0; i < state.size(); ++i) {
    const PixelPosition c = project_to_pixel(m, state.position[i], s.width, s.height);
    const bool near_view_edge = std::abs(c.x) < margin || std::abs(c.x - s.width) < margin ||
                                std::abs(c.y) < margin || std::abs(c.y - s.height) < margin;
    if (!c.in_view && !near_view_edge) continue;  // clipped points vanish whole
    const int x0 = std::max(0, static_cast<int>(std::floor(c.x - half - 1))),
              x1 = std::min(static_cast<int>(s.width) - 1, static_cast<int>(std::ceil(c.x + half + 1)));
    const int y0 = std::max(0, static_cast<int>(std::floor(c.y - half - 1))),
              y1 = std::min(static_cast<int>(s.height) - 1, static_cast<int>(std::ceil(c.y + half + 1)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double dx = std::abs(x + 0.5 - c.x), dy = std::abs(y + 0.5 - c.y);
        const std::size_t p = std::size_t(y) * s.width + std::size_t(x);
        const bool inside_square = dx < half && dy < half;
        const bool on_square_edge = (std::abs(dx - half) < margin && dy < half + margin) ||
                                    (std::abs(dy - half) < margin && dx < half + margin);
        const double r = std::hypot(dx, dy);
        const bool on_rim = s.round_points && std::abs(r - half) < margin;
        if (near_view_edge && (inside_square || on_square_edge)) ref.ambiguous[p] = true;
        if (on_square_edge || (on_rim && dx < half + margin && dy < half + margin)) ref.ambiguous[p] = true;
        if (!c.in_view || !inside_square || (s.round_points && r > half)) continue;
        if (c.depth > depth[p]) continue;
        depth[p] = c.depth;
        const Rgba& k = colors[i];
        out.rgba[4 * p] = k.r, out.rgba[4 * p + 1] = k.g, out.rgba[4 * p + 2] = k.b, out.rgba[4 * p + 3] = k.a;
      }
  }
  return ref;
}

struct ImageDifference {
  std::size_t pixels = 0;      // pixels whose channels differ by more than the tolerance
  int max_channel = 0;         // the largest channel difference anywhere
  std::uint32_t first_x = 0, first_y = 0;
};
// Pixels marked in `skip` (ReferenceImage::ambiguous) are left out.
inline ImageDifference difference(const Image& a, const Image& b, int tolerance,
                                  const std::vector<bool>* skip = nullptr) {
  ImageDifference d;
  for (std::uint32_t y = 0; y < a.height; ++y)
    for (std::uint32_t x = 0; x < a.width; ++x) {
      if (skip != nullptr && (*skip)[std::size_t{y} * a.width + x]) continue;
      const int c = channel_distance(pixel(a, x, y), pixel(b, x, y));
      d.max_channel = std::max(d.max_channel, c);
      if (c > tolerance && d.pixels++ == 0) d.first_x = x, d.first_y = y;
    }
  return d;
}

// Pixels that differ from the background (drawn particles).
inline std::size_t covered_pixels(const Image& image, const Rgba& background) {
  std::size_t n = 0;
  for (std::uint32_t y = 0; y < image.height; ++y)
    for (std::uint32_t x = 0; x < image.width; ++x) n += channel_distance(pixel(image, x, y), background) > 1;
  return n;
}

}  // namespace sph::test
