#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 1: density by the poly6 sum over neighbours (self included), then the equation of state.
// brute: every particle from global memory (the paper). brute_tiled: the same sum in the same
// order, positions staged through shared memory a work group's worth at a time (n-body style).
// grid: the particles of the 3 (2D) or 9 (3D) rows of cells around the particle's own, on the
// cell-sorted copy of the positions; the results land in sorted order (the slots of this step).
// Mirror walls add each neighbour's images for particles within h of a wall (common.glsl).
// The grid's options: the pruned search (GRID_PRUNE, common.glsl's grid_search), and the
// neighbour list (NEIGHBOR_LIST): every candidate within search_h of the particle, or with an
// image that close, is appended in the order visited, or (LIST_BITS) marked by its bit in its row's
// word (so force.comp, reading the list, sums exactly the pairs and images its own cell search
// would, in the same order).
#define SPH_NEIGHBOR_LIST 1
#include "common.glsl"

// GRID_PACK: the force pass's neighbour data, (x, p) and (v, rho) per slot.
layout(std430, binding = 16) buffer PackedPositionPressureBuffer { vec4 packed_position_pressure[]; };
layout(std430, binding = 17) buffer PackedVelocityDensityBuffer { vec4 packed_velocity_density[]; };

// Only one is used once DIM is specialised: 2D stages just x and y (8 bytes a particle).
shared vec2 tile_xy[gl_WorkGroupSize.x];
shared vec4 tile_xyz[gl_WorkGroupSize.x];

// ---- the stage (GRID_STAGE) ---------------------------------------------------------------------
// The slots are in cell order, x fastest, so a group's particles lie in a few consecutive rows of
// cells, its "home rows" (one or two, usually). For each home row the group takes the union of its
// particles' search boxes (cells_around's, or grid_search's ranges) and gathers, for every row
// (y, z) of that box, the slots of the box's x range (one contiguous range a row) into shared
// memory: row entry e holds slots [stage_slot[e], ...) from stage index stage_base[e] on. A
// particle's piece [a, b) of row (y, z) lies inside its home row's entry for (y, z), so its
// candidate j is stage index j - stage_slot[e] + stage_base[e]: the same positions, in the same
// order, read from shared memory instead of through the caches, each gathered once per group
// instead of once per particle that tests it. A group whose home rows, row entries or particles
// exceed the stage's room reads sorted_position as without the stage; each group records which
// it did (stage_groups: 1 staged, 2 not).
layout(std430, binding = 18) buffer StageGroupsBuffer { uint stage_groups[]; };
// The tables' sizes (kernels/program.cpp counts the shared memory they take against the device's).
const uint STAGE_HOME_ROWS = 4u;
const uint STAGE_ROWS = 64u;
shared uint stage_box[STAGE_HOME_ROWS * 6u];    // per home row: lo.xyz, hi.xyz (lo > hi: no particle)
shared uint stage_first[STAGE_HOME_ROWS + 1u];  // each home row's first row entry
shared uint stage_slot[STAGE_ROWS];             // each row entry's first slot
shared uint stage_base[STAGE_ROWS + 1u];        // each row entry's first stage index
shared uint stage_fits;
shared float stage_x[GRID_STAGE + 1u];
shared float stage_y[GRID_STAGE + 1u];
shared float stage_z[GRID_STAGE + 1u];

struct Stage {
  bool on;    // the group's rows are in shared memory
  uint home;  // the particle's home row, counted from the group's first
};

uint cell_row(uvec3 c) { return c.z * P.grid_dims.y + c.y; }

// Called by every invocation of the group (it has barriers), in range or not; c is the particle's
// cell, lo and hi its search box.
Stage stage_rows(bool in_range, uvec3 c, uvec3 lo, uvec3 hi) {
  const uint lane = gl_LocalInvocationID.x;
  const uint wg = gl_WorkGroupSize.x;
  const uint first_slot = group_index() * wg;
  for (uint k = lane; k < STAGE_HOME_ROWS * 6u; k += wg) stage_box[k] = k % 6u < 3u ? 0xffffffffu : 0u;
  if (lane == 0u) stage_fits = 1u;
  barrier();
  Stage st;
  st.home = 0u;
  if (in_range) {
    st.home = cell_row(c) - cell_row(cell_coords(sorted_position[first_slot].xyz));
    if (st.home >= STAGE_HOME_ROWS) {
      atomicAnd(stage_fits, 0u);
    } else {
      for (uint a = 0u; a < 3u; ++a) {
        atomicMin(stage_box[st.home * 6u + a], lo[a]);
        atomicMax(stage_box[st.home * 6u + 3u + a], hi[a]);
      }
    }
  }
  barrier();
  if (lane == 0u) {
    uint entries = 0u;
    for (uint h = 0u; h < STAGE_HOME_ROWS; ++h) {
      stage_first[h] = entries;
      if (stage_box[h * 6u] <= stage_box[h * 6u + 3u])
        entries += (stage_box[h * 6u + 4u] - stage_box[h * 6u + 1u] + 1u) *
                   (stage_box[h * 6u + 5u] - stage_box[h * 6u + 2u] + 1u);
    }
    stage_first[STAGE_HOME_ROWS] = entries;
    if (entries > STAGE_ROWS) stage_fits = 0u;
  }
  barrier();
  const uint entries = stage_first[STAGE_HOME_ROWS];
  if (stage_fits != 0u) {
    for (uint e = lane; e < entries; e += wg) {
      uint h = 0u;
      while (e >= stage_first[h + 1u]) ++h;
      const uint k = e - stage_first[h];
      const uint ny = stage_box[h * 6u + 4u] - stage_box[h * 6u + 1u] + 1u;
      const uint y = stage_box[h * 6u + 1u] + k % ny;
      const uint z = stage_box[h * 6u + 2u] + k / ny;
      const uint a = cell_scan[cell_index(uvec3(stage_box[h * 6u], y, z))];
      stage_slot[e] = a;
      stage_base[e + 1u] = cell_scan[cell_index(uvec3(stage_box[h * 6u + 3u], y, z)) + 1u] - a;
    }
  }
  barrier();
  if (lane == 0u && stage_fits != 0u) {
    stage_base[0] = 0u;
    for (uint e = 1u; e <= entries; ++e) stage_base[e] += stage_base[e - 1u];
    if (stage_base[entries] > GRID_STAGE) stage_fits = 0u;
  }
  barrier();
  st.on = stage_fits != 0u;
  if (st.on) {
    for (uint e = 0u; e < entries; ++e) {
      const uint from = stage_slot[e];
      const uint to = stage_base[e];
      const uint count = stage_base[e + 1u] - to;
      for (uint k = lane; k < count; k += wg) {
        const vec4 x = sorted_position[from + k];
        stage_x[to + k] = x.x;
        stage_y[to + k] = x.y;
        if (DIM == 3) stage_z[to + k] = x.z;
      }
    }
  }
  if (lane == 0u && first_slot < P.n) stage_groups[group_index()] = st.on ? 1u : 2u;
  barrier();
  return st;
}

// The difference between a stage index and a slot in row (y, z) of the particle's home row (as a
// uint: j + shift wraps to the stage index).
uint stage_shift(Stage st, uint y, uint z) {
  const uint b = st.home * 6u;
  const uint ny = stage_box[b + 4u] - stage_box[b + 1u] + 1u;
  const uint e = stage_first[st.home] + (z - stage_box[b + 2u]) * ny + (y - stage_box[b + 1u]);
  return stage_base[e] - stage_slot[e];
}

vec3 staged_position(uint k) { return vec3(stage_x[k], stage_y[k], DIM == 3 ? stage_z[k] : 0.0); }

// (h^2 - r^2)^3 for r < h, else nothing. Written as a branch: in the brute modes almost every
// pair is out of range and a warp whose lanes all miss skips the body. Returns r2 (the grid's
// neighbour list uses it).
float add_pair(float r2, inout float sum) {
  if (r2 < P.h2) {
    const float w = P.h2 - r2;
    sum += w * w * w;
  }
  return r2;
}

float tile_r2(vec3 xi, uint k) {
  if (DIM == 2) {
    const vec2 d = xi.xy - tile_xy[k];
    return dot(d, d);
  }
  const vec3 d = xi - tile_xyz[k].xyz;
  return dot(d, d);
}

// Mirror walls: the images of a neighbour at xj (only for particles near a wall). Returns the
// smallest squared distance of an image.
float add_images(vec3 xi, vec3 xj, MirrorWalls m, inout float sum) {
  float nearest = 3.0e38;
  for (uint mask = 1u; mask < (1u << DIM); ++mask)
    if ((mask & ~m.near) == 0u) nearest = min(nearest, add_pair(dist2(xi - mirror_image(xj, mask, m)), sum));
  return nearest;
}

// A neighbour and its images; folds to add_pair alone without mirror walls. Returns the smallest
// squared distance of the pair and its images.
float add_neighbor(vec3 xi, vec3 xj, MirrorWalls m, inout float sum) {
  float r2 = add_pair(dist2(xi - xj), sum);
  if (mirror_model() && m.near != 0u) r2 = min(r2, add_images(xi, xj, m, sum));
  return r2;
}

// The grid's candidate j (at xj): its sum, and (NEIGHBOR_LIST) its place in particle i's list when
// it or one of its images lies within search_h. `count` goes on past the capacity (overflow).
// Quads: `quad` gathers four entries, stored when full (the last, partial one after the search).
// Bits: quad.x gathers the bits of the row piece that starts at slot quad.y (add_row_piece).
void add_grid_candidate(uint i, vec3 xi, uint j, vec3 xj, MirrorWalls walls, inout float sum, inout uint count,
                        inout uvec4 quad) {
  const float r2 = add_neighbor(xi, xj, walls, sum);
  if (LIST_BITS) {
    if (r2 < P.search_h * P.search_h) quad.x |= 1u << ((j - quad.y) & 31u);
  } else if (NEIGHBOR_LIST != 0u && r2 < P.search_h * P.search_h) {
    if (count < NEIGHBOR_LIST) {
      if (LIST_QUADS) {
        // A shift register: the newest entry enters at w, so after four the quad holds them in
        // order, with no vector indexed by a variable (which a compiler may keep in memory).
        quad = uvec4(quad.yzw, j);
        if ((count & 3u) == 3u) set_list_quad(count >> 2u, i, quad);
      } else {
        set_list_word(count, i, j);
      }
    }
    ++count;
  }
}

// The candidates of a piece of row r, slots [slots.x, slots.y): from the stage when the group has
// one, else from sorted_position (GRID_UNROLL: four loads ahead).
void add_row_piece(uint i, vec3 xi, RowCells r, uvec2 slots, Stage st, MirrorWalls walls, inout float sum,
                   inout uint count, inout uvec4 quad) {
  if (LIST_BITS) quad = uvec4(0u, slots.x, 0u, 0u);
  if (GRID_STAGE != 0u && st.on) {
    const uint shift = stage_shift(st, r.y, r.z);
    for (uint j = slots.x; j < slots.y; ++j)
      add_grid_candidate(i, xi, j, staged_position(j + shift), walls, sum, count, quad);
  } else {
    uint j = slots.x;
    if (GRID_UNROLL == 4u) {
      for (; j + 4u <= slots.y; j += 4u) {
        const vec3 x0 = sorted_position[j].xyz;
        const vec3 x1 = sorted_position[j + 1u].xyz;
        const vec3 x2 = sorted_position[j + 2u].xyz;
        const vec3 x3 = sorted_position[j + 3u].xyz;
        add_grid_candidate(i, xi, j, x0, walls, sum, count, quad);
        add_grid_candidate(i, xi, j + 1u, x1, walls, sum, count, quad);
        add_grid_candidate(i, xi, j + 2u, x2, walls, sum, count, quad);
        add_grid_candidate(i, xi, j + 3u, x3, walls, sum, count, quad);
      }
    }
    for (; j < slots.y; ++j) add_grid_candidate(i, xi, j, sorted_position[j].xyz, walls, sum, count, quad);
  }
  // Bits: the row's word, or the overflow mark for a row of more than 32 slots.
  if (LIST_BITS && count <= NEIGHBOR_LIST) {
    if (slots.y - slots.x > 32u) {
      count = NEIGHBOR_LIST + 1u;
    } else {
      set_list_word(count, i, quad.x);
      ++count;
    }
  }
}

vec3 tile_position(uint k) { return DIM == 2 ? vec3(tile_xy[k], 0.0) : tile_xyz[k].xyz; }

void add_tile(vec3 xi, uint k, MirrorWalls m, inout float sum) {
  add_pair(tile_r2(xi, k), sum);
  if (mirror_model() && m.near != 0u) add_images(xi, tile_position(k), m, sum);
}

void main() {
  const uint i = NEIGHBOR_MODE == NEIGHBOR_BRUTE_TILED ? tile_particle() : global_index();
  const bool in_range = i < P.n;
  float sum = 0.0;  // sum of (h^2 - r^2)^3

  if (NEIGHBOR_MODE == NEIGHBOR_BRUTE_TILED) {
    const vec3 xi = in_range ? position[i].xyz : vec3(0.0);
    const MirrorWalls walls = mirror_walls(xi);
    const uint lane = gl_LocalInvocationID.x;
    const uint tile = gl_WorkGroupSize.x;
    const uint part = tile / TILE_SPLIT;  // entries of each tile this invocation sums
    const uint first = tile_part() * part;
    // Every invocation of the group takes part in the loads and barriers, in_range or not.
    for (uint base = 0; base < P.n; base += tile) {
      const uint j = base + lane;
      if (j < P.n) {
        if (DIM == 2)
          tile_xy[lane] = position[j].xy;
        else
          tile_xyz[lane] = position[j];
      }
      barrier();
      if (base + tile <= P.n && part % 4 == 0) {
        // A full tile: a constant trip count, unrolled by four so that four independent
        // distance tests are in flight per lane (the sum itself stays in ascending j order).
        for (uint k = first; k < first + part; k += 4) {
          add_tile(xi, k, walls, sum);
          add_tile(xi, k + 1, walls, sum);
          add_tile(xi, k + 2, walls, sum);
          add_tile(xi, k + 3, walls, sum);
        }
      } else {
        const uint count = min(tile, P.n - base);
        for (uint k = first; k < min(first + part, count); ++k) add_tile(xi, k, walls, sum);
      }
      barrier();
    }
    if (TILE_SPLIT > 1) {
      // The parts' sums, added in part order by the first part's invocation (tile_xyz is free
      // after the last barrier; in 2D too, it is declared either way).
      tile_xyz[lane].x = sum;
      barrier();
      if (tile_part() != 0u) return;
      sum = tile_xyz[lane].x;
      for (uint s = 1u; s < TILE_SPLIT; ++s) sum += tile_xyz[lane + s * tile_particles()].x;
    }
  } else if (NEIGHBOR_MODE == NEIGHBOR_GRID) {
    // With the stage every invocation takes part in the group's gathering (barriers) first.
    // (Written so that, the stage off, the specialised code is the plain early return and load.)
    if (GRID_STAGE == 0u) {
      if (!in_range) return;
    }
    const vec3 xi = GRID_STAGE == 0u || in_range ? sorted_position[i].xyz : vec3(0.0);
    const MirrorWalls walls = mirror_walls(xi);
    uint count = 0u;
    uvec4 quad = uvec4(0u);
    // The search box: the pruned search's ranges, or the 3 cells around on each axis.
    GridSearch g;
    CellSpan s;
    if (GRID_PRUNE) {
      g = grid_search(xi, walls);
      s.lo = g.lo;
      s.hi = g.hi;
    } else {
      s = cells_around(cell_coords(xi));
    }
    Stage st;
    st.on = false;
    st.home = 0u;
    if (GRID_STAGE != 0u) {
      st = stage_rows(in_range, cell_coords(xi), s.lo, s.hi);
      if (!in_range) return;
    }
    if (GRID_PRUNE) {
      const uint rows = grid_rows(g);
      for (uint t = 0u; t < rows; ++t) {
        const RowCells r = grid_row_cells(g, t);
        for (uint k = 0u; k < r.pieces; ++k) add_row_piece(i, xi, r, row_piece(r, k), st, walls, sum, count, quad);
      }
    } else {
      for (uint z = s.lo.z; z <= s.hi.z; ++z)
        for (uint y = s.lo.y; y <= s.hi.y; ++y) {
          const RowCells r = row_cells(y, z, s.lo.x, s.hi.x);
          for (uint k = 0u; k < r.pieces; ++k) add_row_piece(i, xi, r, row_piece(r, k), st, walls, sum, count, quad);
        }
    }
    // The count, or the capacity + 1 for a list that overflowed (force.comp then searches the cells;
    // bits: the rows, add_row_piece counts them).
    if (NEIGHBOR_LIST != 0u) {
      if (LIST_QUADS && count <= NEIGHBOR_LIST && (count & 3u) != 0u) {
        // The last r entries of the register, moved to the quad's first r places.
        const uint r = count & 3u;
        const uvec4 last = r == 1u ? uvec4(quad.w, 0u, 0u, 0u) : r == 2u ? uvec4(quad.zw, 0u, 0u) : uvec4(quad.yzw, 0u);
        set_list_quad(count >> 2u, i, last);
      }
      set_list_count(i, min(count, NEIGHBOR_LIST + 1u));
    }
  } else {
    const vec3 xi = in_range ? position[i].xyz : vec3(0.0);
    const MirrorWalls walls = mirror_walls(xi);
    for (uint j = 0; j < P.n; ++j) add_neighbor(xi, position[j].xyz, walls, sum);
  }
  if (!in_range) return;
  const float rho = P.mass * P.poly6 * sum;
  float p = P.stiffness * (rho - P.rest_density);
  if (CLAMP_PRESSURE) p = max(p, 0.0);
  density[i] = rho;
  pressure[i] = p;
  if (NEIGHBOR_MODE == NEIGHBOR_GRID && GRID_PACK) {
    packed_position_pressure[i] = vec4(sorted_position[i].xyz, p);
    packed_velocity_density[i] = vec4(HAS_VISCOSITY ? sorted_velocity[i].xyz : vec3(0.0), rho);
  }
}
