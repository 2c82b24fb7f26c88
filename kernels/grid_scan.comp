#version 450
#extension GL_GOOGLE_include_directive : require
// Grid pass 2, one level of a multi-level exclusive prefix sum over cell_scan, in place: each
// work group scans SCAN_BLOCK = 2 x its size consecutive elements of the level (two a thread,
// then a Hillis-Steele scan of the thread totals in shared memory) and writes the block's total
// to the next level, which the next pass scans the same way, up to a level of one block.
// grid_scan_add.comp then adds each block's scanned total back, level by level, downwards.
#include "common.glsl"

shared uint partial[gl_WorkGroupSize.x];

void main() {
  const uint block = group_index();
  const uint lane = gl_LocalInvocationID.x;
  const uint first = block * SCAN_BLOCK + 2u * lane;
  const uint a = first < SCAN_COUNT ? cell_scan[SCAN_OFFSET + first] : 0u;
  const uint b = first + 1u < SCAN_COUNT ? cell_scan[SCAN_OFFSET + first + 1u] : 0u;
  partial[lane] = a + b;
  barrier();
  for (uint step = 1u; step < gl_WorkGroupSize.x; step <<= 1) {
    const uint add = lane >= step ? partial[lane - step] : 0u;
    barrier();
    partial[lane] += add;
    barrier();
  }
  const uint inclusive = partial[lane];
  const uint exclusive = inclusive - (a + b);
  if (first < SCAN_COUNT) cell_scan[SCAN_OFFSET + first] = exclusive;
  if (first + 1u < SCAN_COUNT) cell_scan[SCAN_OFFSET + first + 1u] = exclusive + a;
  // Groups past the level's end (a 2D grid of groups rounds up) have no block to report.
  const uint blocks = (SCAN_COUNT + SCAN_BLOCK - 1u) / SCAN_BLOCK;
  if (SCAN_SUMS != SCAN_NO_SUMS && lane == gl_WorkGroupSize.x - 1u && block < blocks)
    cell_scan[SCAN_SUMS + block] = inclusive;
}
