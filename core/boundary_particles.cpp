#include "core/boundary_particles.hpp"

#include <cmath>

#include "core/error.hpp"
#include "core/format.hpp"

namespace sph {

BoundaryLattice boundary_lattice(const SimParams& p) {
  BoundaryLattice b;
  const int d = p.dimension;
  const double dx = std::pow(p.mass / p.rest_density, 1.0 / d);
  std::vector<double> axis_coords[3];
  std::size_t inside[3] = {1, 1, 1};
  b.box = p.box;
  b.mass = p.rest_density;
  for (int a = 0; a < d; ++a) {
    const double width = p.box.max[a] - p.box.min[a];
    const double cells = std::max(1.0, std::round(width / dx));
    b.spacing[a] = width / cells;
    b.mass *= b.spacing[a];
    const int layers = static_cast<int>(std::ceil(p.h / b.spacing[a] - 1e-9));
    b.layers = std::max(b.layers, layers);
    for (int i = -layers; i < static_cast<int>(cells) + layers; ++i)
      axis_coords[a].push_back(p.box.min[a] + (i + 0.5) * b.spacing[a]);
    inside[a] = static_cast<std::size_t>(cells);
    b.box.min[a] -= layers * b.spacing[a];
    b.box.max[a] += layers * b.spacing[a];
  }
  if (d == 2) axis_coords[2] = {p.box.min.z};
  std::size_t total = 1;
  for (int a = 0; a < 3; ++a) total *= axis_coords[a].size();
  if (total - (d == 3 ? inside[0] * inside[1] * inside[2] : inside[0] * inside[1]) > static_cast<std::size_t>(kMaxParticles))
    throw InvalidInput(cat("boundary particles: the walls would need more than ", kMaxParticles, " particles"));
  for (double z : axis_coords[2])
    for (double y : axis_coords[1])
      for (double x : axis_coords[0]) {
        const glm::dvec3 q(x, y, z);
        bool outside = false;
        for (int a = 0; a < d; ++a) outside = outside || q[a] < p.box.min[a] || q[a] > p.box.max[a];
        if (outside) b.position.push_back(q);
      }
  return b;
}

}  // namespace sph
