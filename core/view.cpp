#include "core/view.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/ext/matrix_clip_space.hpp>
#include <glm/ext/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/vec4.hpp>

#include "core/error.hpp"
#include "core/format.hpp"

namespace sph {

glm::mat4 ortho_box_view(const Box& box, std::uint32_t width, std::uint32_t height) {
  const double w = std::max(box.max.x - box.min.x, 1e-30), h = std::max(box.max.y - box.min.y, 1e-30);
  const double frame_aspect = static_cast<double>(std::max(width, 1u)) / std::max(height, 1u);
  // Half extents of the view: the box's, grown along one axis to the frame's aspect.
  double half_x = w / 2, half_y = h / 2;
  if (w / h < frame_aspect)
    half_x = half_y * frame_aspect;
  else
    half_y = half_x / frame_aspect;
  const glm::dvec3 c = (box.min + box.max) * 0.5;
  // z spans the box so that a 3D scene seen from the front stays inside the clip volume.
  const double depth = std::max(box.max.z - box.min.z, 1e-6);
  const glm::dmat4 m = glm::ortho(c.x - half_x, c.x + half_x, c.y - half_y, c.y + half_y, -(box.max.z + depth),
                                  -(box.min.z - depth));
  return glm::mat4(m);
}

std::uint32_t inner_width(std::uint32_t width, const Insets& in) {
  const std::uint64_t taken = std::uint64_t{in.left} + in.right;
  return taken + 1 >= width ? 1u : static_cast<std::uint32_t>(width - taken);
}

std::uint32_t inner_height(std::uint32_t height, const Insets& in) {
  const std::uint64_t taken = std::uint64_t{in.top} + in.bottom;
  return taken + 1 >= height ? 1u : static_cast<std::uint32_t>(height - taken);
}

glm::mat4 into_region(const glm::mat4& m, const Insets& in, std::uint32_t width, std::uint32_t height) {
  const double w = std::max(width, 1u), h = std::max(height, 1u);
  const double iw = inner_width(width, in), ih = inner_height(height, in);
  // The region's centre in clip coordinates (y up) and its size relative to the frame; the shift
  // multiplies clip w, so after the divide it is a plain shift of the image.
  const double cx = (2.0 * in.left + iw) / w - 1.0, cy = 1.0 - (2.0 * in.top + ih) / h;
  glm::dmat4 region(1.0);
  region[0][0] = iw / w;
  region[1][1] = ih / h;
  region[3][0] = cx;
  region[3][1] = cy;
  return glm::mat4(region * glm::dmat4(m));
}

glm::mat4 orbit_view(const Box& box, const OrbitCamera& cam, std::uint32_t width, std::uint32_t height) {
  const glm::dvec3 centre = (box.min + box.max) * 0.5;
  const double radius = glm::length(box.max - box.min) * 0.5;
  const double yaw = glm::radians(cam.yaw_deg), pitch = glm::radians(std::clamp(cam.pitch_deg, -89.0, 89.0));
  const double distance = std::max(cam.distance, 1.05) * radius;
  const glm::dvec3 eye =
      centre + distance * glm::dvec3(std::sin(yaw) * std::cos(pitch), std::sin(pitch), std::cos(yaw) * std::cos(pitch));
  const glm::dmat4 view = glm::lookAt(eye, centre, glm::dvec3(0, 1, 0));
  const double aspect = static_cast<double>(std::max(width, 1u)) / std::max(height, 1u);
  const glm::dmat4 projection =
      glm::perspective(glm::radians(cam.fov_y_deg), aspect, std::max(distance - radius, 1e-3 * radius) * 0.5,
                       (distance + radius) * 2.0);
  return glm::mat4(projection * view);
}

void set_view_projection(DrawSettings& s, const glm::mat4& m) {
  const float* p = glm::value_ptr(m);  // glm is column-major, as DrawSettings wants
  std::copy(p, p + 16, s.view_projection);
}

glm::mat4 view_projection(const DrawSettings& s) { return glm::make_mat4(s.view_projection); }

PixelPosition project_to_pixel(const glm::mat4& m, const glm::dvec3& world, std::uint32_t width,
                               std::uint32_t height) {
  const glm::dvec4 clip = glm::dmat4(m) * glm::dvec4(world, 1.0);
  PixelPosition out;
  if (!(clip.w > 0.0)) return out;
  const glm::dvec3 ndc = glm::dvec3(clip) / clip.w;
  out.x = (ndc.x + 1.0) * 0.5 * width;
  out.y = (1.0 - ndc.y) * 0.5 * height;  // rows top to bottom
  out.depth = (ndc.z + 1.0) * 0.5;
  out.in_view = std::abs(ndc.x) <= 1.0 && std::abs(ndc.y) <= 1.0 && std::abs(ndc.z) <= 1.0;
  return out;
}

std::array<float, 3> ramp_color(double t) {
  const double x = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * (kRampStops - 1);
  const auto i = std::min<std::size_t>(static_cast<std::size_t>(x), kRampStops - 2);
  const float f = static_cast<float>(x - static_cast<double>(i));
  std::array<float, 3> c{};
  for (std::size_t k = 0; k < 3; ++k) c[k] = kRamp[i][k] + (kRamp[i + 1][k] - kRamp[i][k]) * f;
  return c;
}

std::string_view to_string(ColorField f) {
  switch (f) {
    case ColorField::none: return "none";
    case ColorField::speed: return "speed";
    case ColorField::density: return "density";
    case ColorField::pressure: return "pressure";
  }
  return "?";
}

ColorField parse_color_field(std::string_view name) {
  for (ColorField f : {ColorField::none, ColorField::speed, ColorField::density, ColorField::pressure})
    if (name == to_string(f)) return f;
  throw InvalidInput(cat("unknown colour field '", name, "' (known: none, speed, density, pressure)"));
}

double field_value(ColorField field, const ParticleState& s, std::size_t i) {
  switch (field) {
    case ColorField::none: return 0.0;
    case ColorField::speed: {
      const glm::dvec3 v = s.velocity[i];
      return s.dimension == 2 ? std::hypot(v.x, v.y) : glm::length(v);
    }
    case ColorField::density: return s.density[i];
    case ColorField::pressure: return s.pressure[i];
  }
  return 0.0;
}

std::array<float, 2> default_field_range(ColorField field, const SimParams& p, double fluid_height,
                                         const ParticleState& state) {
  if (field == ColorField::none) return {0.0f, 1.0f};
  if (field == ColorField::speed) {
    const double v = std::sqrt(2.0 * glm::length(p.gravity) * std::max(fluid_height, 0.0));
    return {0.0f, static_cast<float>(v > 0.0 ? v : 1.0)};
  }
  std::vector<double> values;
  values.reserve(state.size());
  for (std::size_t i = 0; i < state.size(); ++i) {
    const double v = field_value(field, state, i);
    if (std::isfinite(v)) values.push_back(v);
  }
  if (values.empty()) return {0.0f, 1.0f};
  std::sort(values.begin(), values.end());
  auto at = [&](double q) { return values[static_cast<std::size_t>(q * static_cast<double>(values.size() - 1))]; };
  double lo = at(0.02), hi = at(0.98);
  if (!(hi > lo)) {
    // A uniform field: a range around its value, so that it maps to the middle of the ramp.
    const double pad = std::max(std::abs(lo) * 0.05, field == ColorField::density ? p.rest_density * 0.01 : 1.0);
    lo -= pad, hi += pad;
  }
  return {static_cast<float>(lo), static_cast<float>(hi)};
}

}  // namespace sph
