#pragma once
// A uniform grid of cells of size >= h over the box, built by counting sort (stable: particles
// keep ascending index order inside a cell). Used by the CPU reference in grid mode, by metrics
// that need neighbours, and by tests as the independent neighbour-set expectation. The GPU grid
// (kernels/program.cpp) uses the same layout, so both sort particles into the same cells.
#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "core/sim_config.hpp"

namespace sph {

// How the box is cut into cells. Every neighbour (r < min_cell_size) of a particle lies in the
// 3^dim cells around its own only if cells are at least min_cell_size wide, and the cell of a
// particle is computed in float on the GPU: a cell exactly h wide would let rounding put two
// particles 0.99999 h apart two cells apart. So cells are wider than min_cell_size by a margin
// that covers the float error of (x - box_min) * (dims / extent) (see grid_layout in the .cpp).
// A box much larger than the particles' spacing would need more cells than particles warrant:
// above max_cells the cells grow (still >= min_cell_size, so still correct, just more candidates).
struct GridLayout {
  std::array<int, 3> dims{1, 1, 1};  // cells per axis (1 on axes beyond the dimension)
  glm::dvec3 width{0.0};             // cell width per axis (0 on axes beyond the dimension)
  std::uint64_t cells = 1;
};
GridLayout grid_layout(const Box& box, int dimension, double min_cell_size, std::uint64_t max_cells);
// The relative margin of a cell's width over the minimum, for `cells_across` cells: it covers
// the float error of the GPU's cell computation with a factor of two (see the .cpp). Also the
// GPU's pruned search's margin, in cells (kernels/program.cpp).
double float_margin(double cells_across);

// The grid's cell budget for N particles (the GPU grid's and the CPU cell list's): a few cells
// per particle, whatever the box, so a tiny h or a huge box costs candidates, never memory.
std::uint64_t grid_max_cells(std::int64_t particles);

class CellList {
 public:
  // At most grid_max_cells(particles) cells (see GridLayout).
  CellList(const Box& box, int dimension, double cell_size, std::int64_t particles);
  void build(const std::vector<glm::dvec3>& positions);

  // Calls f(j) for every particle j in the 3^dim cells around p (candidates: the caller tests the
  // distance), in cell order then ascending index.
  template <class F>
  void for_each_candidate(const glm::dvec3& p, F&& f) const {
    const auto c = cell_of(p);
    const auto& dims = layout_.dims;
    const int zr = dimension_ == 3 ? 1 : 0;
    for (int dz = -zr; dz <= zr; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = c[0] + dx, y = c[1] + dy, z = c[2] + dz;
          if (x < 0 || y < 0 || z < 0 || x >= dims[0] || y >= dims[1] || z >= dims[2]) continue;
          const std::size_t cell = index(x, y, z);
          for (std::uint32_t k = start_[cell]; k < start_[cell + 1]; ++k) f(order_[k]);
        }
  }

  std::array<int, 3> cell_of(const glm::dvec3& p) const;
  const std::array<int, 3>& dims() const { return layout_.dims; }
  const GridLayout& layout() const { return layout_; }

 private:
  std::size_t index(int x, int y, int z) const {
    const auto& d = layout_.dims;
    return (static_cast<std::size_t>(z) * static_cast<std::size_t>(d[1]) + static_cast<std::size_t>(y)) *
               static_cast<std::size_t>(d[0]) + static_cast<std::size_t>(x);
  }
  Box box_;
  int dimension_;
  GridLayout layout_;
  std::vector<std::uint32_t> start_;  // cells + 1
  std::vector<std::uint32_t> order_;  // particle indices sorted by cell
};

}  // namespace sph
