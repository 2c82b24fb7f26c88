#pragma once
// A uniform grid of cells of size >= h over the box, built by counting sort (stable: particles
// keep ascending index order inside a cell). Used by the CPU reference in grid mode, by metrics
// that need neighbours, and by tests as the independent neighbour-set expectation.
#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "core/sim_config.hpp"

namespace sph {

class CellList {
 public:
  CellList(const Box& box, int dimension, double cell_size);
  void build(const std::vector<glm::dvec3>& positions);

  // Calls f(j) for every particle j in the 3^dim cells around p (candidates: the caller tests the
  // distance), in cell order then ascending index.
  template <class F>
  void for_each_candidate(const glm::dvec3& p, F&& f) const {
    const auto c = cell_of(p);
    const int zr = dimension_ == 3 ? 1 : 0;
    for (int dz = -zr; dz <= zr; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = c[0] + dx, y = c[1] + dy, z = c[2] + dz;
          if (x < 0 || y < 0 || z < 0 || x >= dims_[0] || y >= dims_[1] || z >= dims_[2]) continue;
          const std::size_t cell = index(x, y, z);
          for (std::uint32_t k = start_[cell]; k < start_[cell + 1]; ++k) f(order_[k]);
        }
  }

  std::array<int, 3> cell_of(const glm::dvec3& p) const;
  const std::array<int, 3>& dims() const { return dims_; }

 private:
  std::size_t index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * static_cast<std::size_t>(dims_[1]) + static_cast<std::size_t>(y)) *
               static_cast<std::size_t>(dims_[0]) + static_cast<std::size_t>(x);
  }
  Box box_;
  int dimension_;
  double cell_size_;
  std::array<int, 3> dims_{1, 1, 1};
  std::vector<std::uint32_t> start_;  // cells + 1
  std::vector<std::uint32_t> order_;  // particle indices sorted by cell
};

}  // namespace sph
