#version 450
// Flat-coloured points: the paper's squares, or discs (sprites) cut from them.
layout(constant_id = 1) const bool ROUND_POINTS = false;

layout(location = 0) flat in vec4 v_color;
layout(location = 0) out vec4 out_color;

void main() {
  // gl_PointCoord has its origin at the top left in both APIs: a disc is the same either way.
  if (ROUND_POINTS && length(gl_PointCoord - vec2(0.5)) > 0.5) discard;
  out_color = v_color;
}
