#pragma once
// The particle draw both GPU backends execute: the embedded SPIR-V of kernels/draw/particles.vert
// and .frag, the C++ mirror of their parameter block, their specialization constants, and which
// simulation buffer feeds which vertex attribute. The renderers (backend_vulkan/vulkan_renderer.*,
// backend_opengl/gl_renderer.*) differ only in API calls.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "core/backend.hpp"

namespace sph::draw {

// The modules exactly as embedded (validated for vulkan1.0 and opengl4.5 at build time).
std::span<const std::uint32_t> vertex_spirv();
std::span<const std::uint32_t> fragment_spirv();

// Uniform binding of DrawParams: apart from the kernels' parameter block (binding 0).
inline constexpr std::uint32_t kDrawParamsBinding = 7;
// Vertex attributes and the vertex-buffer bindings that feed them (one buffer each).
inline constexpr std::uint32_t kPositionLocation = 0;  // the position buffer, vec4 per particle
inline constexpr std::uint32_t kFieldLocation = 1;     // the colouring field's buffer

// Specialization constant ids: the vertex shader's field, the fragment shader's point shape.
enum SpecId : std::uint32_t { kSpecField = 0, kSpecRoundPoints = 1 };
// kSpecField's value for the box outline: colour from the vertex (not a ColorField).
inline constexpr std::uint32_t kFieldVertexColor = 4;

// std140 mirror of `uniform DrawParams` in particles.vert.
struct DrawParams {
  float clip_from_world[16];  // column-major, in the API's clip conventions
  float color[4];
  float ramp[4];  // value at the ramp's start, 1 / span, point size, unused
};
static_assert(offsetof(DrawParams, clip_from_world) == 0);
static_assert(offsetof(DrawParams, color) == 64);
static_assert(offsetof(DrawParams, ramp) == 80);
static_assert(sizeof(DrawParams) == 96);

// DrawSettings' matrix is in OpenGL's default conventions (clip y up, z in [-w, w]). Both
// renderers rasterise in Vulkan's: framebuffer row 0 at the top, depth z / w in [0, 1]. The
// OpenGL renderer gets there with glClipControl(GL_UPPER_LEFT, GL_ZERO_TO_ONE), which flips y
// itself; the Vulkan renderer folds y -> -y into the matrix. Both fold z -> (z + w) / 2 in. So
// both APIs compute the same window coordinates with the same arithmetic and break the same
// ties (a point edge exactly on a pixel centre, as on the paper's lattice) the same way, and the
// image is stored top row first in both, as read_image returns it.
enum class ClipConvention { opengl_upper_left, vulkan };
DrawParams make_params(const DrawSettings& settings, ClipConvention convention);

// Which of the program's storage buffers (kernels::StorageBuffer::name) feeds kFieldLocation,
// with how many 32-bit floats a particle has there. Uncoloured points read the position buffer
// again (the attribute must be fed even when the shader ignores it).
struct FieldSource {
  std::string_view buffer;
  std::uint32_t components;  // 4 (vec4 per particle) or 1 (float)
};
FieldSource field_source(ColorField field);
inline constexpr std::string_view kPositionBuffer = "position";

// The box outline (DrawSettings::box_outline): line-list vertices, each a position (x, y, z, 1)
// followed by its colour (r, g, b, a), interleaved (32-byte stride: position at 0, colour at
// 16). 12 edges in 3D, the rectangle's 4 in 2D (at z = 0).
inline constexpr std::uint32_t kOutlineStride = 32;
inline constexpr float kOutlineColor[4] = {0.45f, 0.45f, 0.45f, 1.0f};
std::vector<float> box_outline_vertices(const float (&box_min)[4], const float (&box_max)[4], int dimension);

// Throws InvalidInput for settings no device could draw (an empty image, a point size that is
// not positive, a non-finite matrix or range), Unsupported for ones over this device's limits.
void check_settings(const DrawSettings& settings, std::uint32_t max_image_size, float max_point_size);

}  // namespace sph::draw
