#pragma once
// How the particles are looked at: cameras that fill DrawSettings::view_projection (column-major,
// OpenGL conventions: y up, clip z in [-1, 1]; the Vulkan backend adapts it), the colour ramp of
// DrawSettings::field, and where a world point lands in the image. Backend-neutral: the renderers
// and the tests that check their pixels use the same definitions.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "core/backend.hpp"
#include "core/particle_state.hpp"
#include "core/sim_config.hpp"

namespace sph {

// Seen straight down -z, scaled uniformly so that the box's x-y rectangle fits the frame and is
// centred in it: the paper's box [-1, 1]^2 in a square frame is the identity (the box fills it).
glm::mat4 ortho_box_view(const Box& box, std::uint32_t width, std::uint32_t height);

// A perspective camera orbiting the box's centre. Angles in degrees: yaw about the vertical (y)
// axis, 0 looking along -z; pitch above the horizon. `distance` is in units of the box's
// half-diagonal, by default just enough that the whole box is in view.
struct OrbitCamera {
  double yaw_deg = 35.0;
  double pitch_deg = 25.0;
  double distance = 3.0;  // the whole box in view at the default field of view and angles
  double fov_y_deg = 40.0;
};
glm::mat4 orbit_view(const Box& box, const OrbitCamera& camera, std::uint32_t width, std::uint32_t height);

// Pixels kept free at a frame's edges (the colour bar, a margin that keeps the box's outline in view).
struct Insets {
  std::uint32_t left = 0, top = 0, right = 0, bottom = 0;
};
// The frame less its insets (at least one pixel each way).
std::uint32_t inner_width(std::uint32_t width, const Insets& insets);
std::uint32_t inner_height(std::uint32_t height, const Insets& insets);
// A camera made for the inner_width x inner_height region, moved into that region of the whole
// width x height frame (a clip-space scale and shift; exact for perspective cameras too).
glm::mat4 into_region(const glm::mat4& clip_from_world, const Insets& insets, std::uint32_t width,
                      std::uint32_t height);

void set_view_projection(DrawSettings& settings, const glm::mat4& clip_from_world);
glm::mat4 view_projection(const DrawSettings& settings);

// Where a world point lands in a width x height image: x from the left edge, y down from the top
// edge, in pixels (pixel (i, j)'s centre is (i + 0.5, j + 0.5)); depth in [0, 1]. `in_view`: inside
// the clip volume.
struct PixelPosition {
  double x = 0.0, y = 0.0, depth = 0.0;
  bool in_view = false;
};
PixelPosition project_to_pixel(const glm::mat4& clip_from_world, const glm::dvec3& world, std::uint32_t width,
                               std::uint32_t height);

// The colour ramp of coloured fields (t in [0, 1], clamped): blue (low) through cyan, green and
// orange to red (high), dark enough at every point to read on the paper's light grey. The same
// stops are in kernels/draw/particles.vert.
inline constexpr std::size_t kRampStops = 5;
inline constexpr float kRamp[kRampStops][3] = {
    {0.19f, 0.25f, 0.72f}, {0.00f, 0.55f, 0.78f}, {0.20f, 0.62f, 0.25f}, {0.93f, 0.60f, 0.05f}, {0.80f, 0.08f, 0.08f}};
std::array<float, 3> ramp_color(double t);

std::string_view to_string(ColorField field);
ColorField parse_color_field(std::string_view name);  // none | speed | density | pressure; InvalidInput

// The value a field colours particle i by (speed is |v| in the scene's dimension).
double field_value(ColorField field, const ParticleState& state, std::size_t i);

// A stated range for a field when the user gives none. Speed: 0 to the free-fall speed from the
// fluid's height, sqrt(2 |g| H) (the dam break's front speed scale). Density and pressure: the
// 2nd to 98th percentile of `state` (after at least one step: before it they are 0), widened to
// a non-empty interval.
std::array<float, 2> default_field_range(ColorField field, const SimParams& params, double fluid_height,
                                         const ParticleState& state);

}  // namespace sph
