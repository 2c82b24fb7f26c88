#version 450
#extension GL_GOOGLE_include_directive : require
// Grid pass 4: each particle's position, velocity and id copied to its sorted slot, the cell's
// first slot plus its rank. The atomic rank of grid_count depends on scheduling; DETERMINISTIC
// ranks by particle id among the cell's particles instead (a few each), so the sorted order,
// every sum's order and so the whole run are bitwise reproducible. That order is also the CPU
// CellList's (ascending index inside a cell).
#define SPH_SORT_KEYS 1
#include "common.glsl"

void main() {
  const uint i = global_index();
  if (i >= P.n) return;
  const uvec2 cr = cell_rank[i];
  const uint first = cell_scan[cr.x];
  const uint id = particle_id[i];
  uint rank = cr.y;
  if (DETERMINISTIC) {
    rank = 0u;
    const uint end = cell_scan[cr.x + 1u];
    for (uint k = first; k < end; ++k) rank += sorted_key[k] < id ? 1u : 0u;
  }
  const uint slot = first + rank;
  sorted_position[slot] = position[i];
  sorted_velocity[slot] = velocity[i];
  sorted_id[slot] = id;
}
