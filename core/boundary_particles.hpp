#pragma once
// The fixed layers of the boundary-particle wall models (WallModel::boundary_free_slip,
// boundary_no_slip) for the CPU reference: where they sit and what each stands for.
#include <vector>

#include <glm/vec3.hpp>

#include "core/sim_config.hpp"

namespace sph {

struct BoundaryLattice {
  std::vector<glm::dvec3> position;
  double mass = 0.0;     // each: rest density times its cell's volume (the product of `spacing`)
  glm::dvec3 spacing{0.0};  // per axis: the box's width over the nearest whole number of fluid spacings
  int layers = 0;        // outside each wall: ceil(h / spacing), the particles a fluid particle's support reaches
  Box box;               // the tank grown by the layers: every boundary particle lies inside it
};

// The lattice of the box's cells of the fluid's spacing (m / rho0)^(1/dim), each axis's spacing
// adjusted so that whole cells tile the box (the walls lie on cell faces, as the fluid's inset
// lattice has them), continued `layers` cells beyond every wall; the cells' centres outside the
// box (on any axis) are the boundary particles, corners included.
BoundaryLattice boundary_lattice(const SimParams& p);

}  // namespace sph
