#version 450
#extension GL_GOOGLE_include_directive : require
// Grid pass 3, one level: adds each block's scanned total (SCAN_SUMS, the level above, already
// complete) to the block's elements. Block 0's total is zero, so threads start at block 1.
#include "common.glsl"

void main() {
  const uint e = global_index() + SCAN_BLOCK;
  if (e >= SCAN_COUNT) return;
  cell_scan[SCAN_OFFSET + e] += cell_scan[SCAN_SUMS + e / SCAN_BLOCK];
}
