#pragma once
// Particle data in structure-of-arrays form, one array per attribute, in double precision on the
// host. Backends convert to their own (float) layout on load and back on read.
#include <cstddef>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace sph {

struct ParticleState {
  int dimension = 2;
  std::vector<glm::dvec3> position;  // z is 0 in 2D
  std::vector<glm::dvec3> velocity;
  std::vector<double> density;   // from the last density pass (0 before the first step)
  std::vector<double> pressure;

  std::size_t size() const { return position.size(); }
  void resize(std::size_t n) {
    position.resize(n);
    velocity.resize(n);
    density.resize(n);
    pressure.resize(n);
  }
};

}  // namespace sph
