#version 450
#extension GL_GOOGLE_include_directive : require
// Grid pass 4a, deterministic runs only: the particle ids scattered to the (atomic-order) slots,
// so that grid_scatter can rank each particle inside its cell by id instead.
#define SPH_SORT_KEYS 1
#include "common.glsl"

void main() {
  const uint i = global_index();
  if (i >= P.n) return;
  const uvec2 cr = cell_rank[i];
  sorted_key[cell_scan[cr.x] + cr.y] = particle_id[i];
}
