#pragma once
// Mirror (ghost) particles of the mirror wall models, for the CPU reference and the metrics; the
// GPU kernels do the same in kernels/common.glsl (mirror_walls, mirror_image).
//
// A particle within h of a wall sees each neighbour j also at j's reflection across that wall,
// and across both walls of a corner (in 3D all combinations: up to 7 images). Only neighbours
// within h of the same wall have an image within h, and those lie in the 3^dim cells around the
// particle, so the images come from the same candidate loop as the neighbours themselves. The
// particle's own image counts too (j = i): it is what pushes a particle off the wall.
#include <glm/vec3.hpp>

#include "core/sim_config.hpp"

namespace sph {

struct MirrorWalls {
  int count = 0;           // walls within h (at most one per axis: the box is wider than 2 h)
  int axis[3] = {0, 0, 0};
  double wall[3] = {0.0, 0.0, 0.0};
  double inward[3] = {0.0, 0.0, 0.0};  // +1 at a min wall, -1 at a max wall
};

inline MirrorWalls mirror_walls(const SimParams& p, const glm::dvec3& x) {
  MirrorWalls m;
  if (!is_mirror(p.wall_model)) return m;
  for (int a = 0; a < p.dimension; ++a) {
    if (x[a] - p.box.min[a] < p.h) {
      m.axis[m.count] = a, m.wall[m.count] = p.box.min[a], m.inward[m.count] = 1.0, ++m.count;
    } else if (p.box.max[a] - x[a] < p.h) {
      m.axis[m.count] = a, m.wall[m.count] = p.box.max[a], m.inward[m.count] = -1.0, ++m.count;
    }
  }
  return m;
}

// Calls f(image_position, velocity_sign, inward_normal) for every image of a neighbour at `xj`
// (mask 1 .. 2^count - 1 over the walls of `m`). velocity_sign is -1 on the mirrored axes and +1
// elsewhere (free slip); inward_normal is the sum of the mirrored walls' inward normals, the
// direction of the push when the image coincides with the particle (a particle on the wall).
template <class F>
void for_each_mirror_image(const MirrorWalls& m, const glm::dvec3& xj, F&& f) {
  for (int mask = 1; mask < (1 << m.count); ++mask) {
    glm::dvec3 x = xj, sign(1.0), normal(0.0);
    for (int b = 0; b < m.count; ++b) {
      if (!(mask & (1 << b))) continue;
      x[m.axis[b]] = 2.0 * m.wall[b] - x[m.axis[b]];
      sign[m.axis[b]] = -1.0;
      normal[m.axis[b]] = m.inward[b];
    }
    f(x, sign, normal);
  }
}

}  // namespace sph
