#version 450
// Draws one point per particle straight from the simulation's buffers, bound as vertex buffers:
// the position buffer at location 0 and, at location 1, the buffer of the field that colours the
// particles (velocity, density or pressure; the position buffer again when uncoloured). No round
// trip through the host. Compiled once; both APIs consume these bytes.

// Which field colours the points: 0 none (DrawParams.color), 1 speed, 2 density, 3 pressure;
// 4: the colour is the attribute itself (the box outline's lines, from a small vertex buffer).
layout(constant_id = 0) const uint FIELD = 0;
const uint FIELD_NONE = 0;
const uint FIELD_SPEED = 1;
const uint FIELD_VERTEX_COLOR = 4;

// Mirrored by sph::draw::DrawParams (static_asserts on every offset). Its own binding, apart from
// the compute kernels' parameter block (binding 0), so neither API rebinds between step and draw.
layout(std140, binding = 7) uniform DrawParams {
  mat4 clip_from_world;  // the API's clip conventions: the Vulkan backend folds its y flip in here
  vec4 color;            // FIELD none
  vec4 ramp;             // x: value at the ramp's start, y: 1 / (range end - start), z: point size
} D;

layout(location = 0) in vec4 position;  // xyz (w unused)
layout(location = 1) in vec4 field;     // velocity xyz, the density / pressure in x, or a colour

layout(location = 0) flat out vec4 v_color;

out gl_PerVertex {
  vec4 gl_Position;
  float gl_PointSize;
};

// Same stops as sph::kRamp (core/view.hpp).
const vec3 RAMP[5] = vec3[5](vec3(0.19, 0.25, 0.72), vec3(0.00, 0.55, 0.78), vec3(0.20, 0.62, 0.25),
                             vec3(0.93, 0.60, 0.05), vec3(0.80, 0.08, 0.08));

vec3 ramp(float t) {
  const float x = clamp(t, 0.0, 1.0) * 4.0;
  const int i = min(int(x), 3);
  return mix(RAMP[i], RAMP[i + 1], x - float(i));
}

void main() {
  gl_Position = D.clip_from_world * vec4(position.xyz, 1.0);
  gl_PointSize = D.ramp.z;
  if (FIELD == FIELD_NONE) {
    v_color = D.color;
  } else if (FIELD == FIELD_VERTEX_COLOR) {
    v_color = field;
  } else {
    // A 2D state keeps z = 0 in velocity, so |v| needs no dimension switch.
    const float value = FIELD == FIELD_SPEED ? length(field.xyz) : field.x;
    const float t = (value - D.ramp.x) * D.ramp.y;
    v_color = vec4(ramp(isnan(t) ? 0.0 : t), 1.0);
  }
}
