#version 450
#extension GL_GOOGLE_include_directive : require
// Grid pass 1 (after cell_scan is zeroed): each particle's cell, counted atomically. The count
// before this particle's increment is its rank among the cell's particles, so the scatter needs
// no second atomic. Ranks depend on the order the atomics ran in (see DETERMINISTIC).
#include "common.glsl"

void main() {
  const uint i = global_index();
  if (i >= P.n) return;
  const uint cell = cell_index(cell_coords(position[i].xyz));
  cell_rank[i] = uvec2(cell, atomicAdd(cell_scan[cell], 1u));
}
