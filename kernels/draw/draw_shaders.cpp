#include "kernels/draw/draw_shaders.hpp"

#include <cmath>
#include <cstring>
#include <iterator>

#include "core/error.hpp"
#include "core/format.hpp"

namespace sph::draw {

namespace embedded {
extern const std::uint32_t particles_vert[];
extern const std::size_t particles_vert_words;
extern const std::uint32_t particles_frag[];
extern const std::size_t particles_frag_words;
}  // namespace embedded

std::span<const std::uint32_t> vertex_spirv() { return {embedded::particles_vert, embedded::particles_vert_words}; }
std::span<const std::uint32_t> fragment_spirv() { return {embedded::particles_frag, embedded::particles_frag_words}; }

DrawParams make_params(const DrawSettings& s, ClipConvention convention) {
  DrawParams p{};
  std::memcpy(p.clip_from_world, s.view_projection, sizeof(p.clip_from_world));
  // clip' = F * clip with F = diag(1, -1 (Vulkan only), 1/2, 1) + (z' += w / 2): applied to
  // each column (x, y, z, w) of the column-major matrix.
  for (int c = 0; c < 4; ++c) {
    float* col = p.clip_from_world + 4 * c;
    if (convention == ClipConvention::vulkan) col[1] = -col[1];
    col[2] = 0.5f * (col[2] + col[3]);
  }
  std::memcpy(p.color, s.color, sizeof(p.color));
  const float span = s.range[1] - s.range[0];
  p.ramp[0] = s.range[0];
  p.ramp[1] = span != 0.0f ? 1.0f / span : 0.0f;
  p.ramp[2] = s.point_size;
  return p;
}

FieldSource field_source(ColorField field) {
  switch (field) {
    case ColorField::speed: return {"velocity", 4};
    case ColorField::density: return {"density", 1};
    case ColorField::pressure: return {"pressure", 1};
    case ColorField::none: break;
  }
  return {kPositionBuffer, 4};
}

std::vector<float> box_outline_vertices(const float (&lo)[4], const float (&hi)[4], int dimension) {
  std::vector<float> out;
  auto corner = [&](int bits) {
    const float z = dimension == 3 ? ((bits & 4) ? hi[2] : lo[2]) : 0.0f;
    out.insert(out.end(), {(bits & 1) ? hi[0] : lo[0], (bits & 2) ? hi[1] : lo[1], z, 1.0f});
    out.insert(out.end(), std::begin(kOutlineColor), std::end(kOutlineColor));
  };
  // Corners as bit masks (x = 1, y = 2, z = 4); an edge joins two corners one bit apart.
  const int corners = dimension == 3 ? 8 : 4;
  for (int a = 0; a < corners; ++a)
    for (int bit = 1; bit < corners; bit <<= 1)
      if (!(a & bit)) {
        corner(a);
        corner(a | bit);
      }
  return out;
}

void check_settings(const DrawSettings& s, std::uint32_t max_image_size, float max_point_size) {
  if (s.width == 0 || s.height == 0)
    throw InvalidInput(cat("the image must not be empty (got ", s.width, " x ", s.height, ")"));
  if (!(s.point_size > 0.0f) || !std::isfinite(s.point_size))
    throw InvalidInput(cat("the point size must be positive (got ", s.point_size, ")"));
  for (float v : s.view_projection)
    if (!std::isfinite(v)) throw InvalidInput("the view-projection matrix has a non-finite entry");
  if (!std::isfinite(s.range[0]) || !std::isfinite(s.range[1]) || (s.field != ColorField::none && !(s.range[1] != s.range[0])))
    throw InvalidInput(cat("the colour range must be two different finite numbers (got ", s.range[0], " to ",
                           s.range[1], ")"));
  if (static_cast<int>(s.field) < 0 || static_cast<int>(s.field) > static_cast<int>(ColorField::pressure))
    throw InvalidInput("unknown colour field");
  if (s.width > max_image_size || s.height > max_image_size)
    throw Unsupported(cat("a ", s.width, " x ", s.height, " image exceeds this device's limit of ", max_image_size,
                          " pixels a side"));
  if (s.point_size > max_point_size)
    throw Unsupported(cat("point size ", s.point_size, " exceeds this device's largest point, ", max_point_size,
                          " pixels"));
}

}  // namespace sph::draw
