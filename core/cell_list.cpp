#include "core/cell_list.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace sph {

CellList::CellList(const Box& box, int dimension, double cell_size)
    : box_(box), dimension_(dimension), cell_size_(cell_size) {
  std::size_t cells = 1;
  for (int a = 0; a < dimension; ++a) {
    const double extent = box.max[a] - box.min[a];
    dims_[a] = std::max(1, static_cast<int>(std::floor(extent / cell_size)));
    cells *= static_cast<std::size_t>(dims_[a]);
  }
  if (cells > (std::size_t{1} << 31)) throw Unsupported("the neighbour grid would exceed 2^31 cells");
  start_.assign(cells + 1, 0);
}

std::array<int, 3> CellList::cell_of(const glm::dvec3& p) const {
  std::array<int, 3> c{0, 0, 0};
  for (int a = 0; a < dimension_; ++a) {
    // Cells are at least cell_size wide (dims = floor(extent / size)); outside the box clamps
    // to the border cells, so escaped particles are still found.
    const double width = (box_.max[a] - box_.min[a]) / dims_[a];
    const double f = std::floor((p[a] - box_.min[a]) / width);
    c[static_cast<std::size_t>(a)] =
        std::isfinite(f) ? static_cast<int>(std::clamp(f, 0.0, static_cast<double>(dims_[a] - 1))) : 0;
  }
  return c;
}

void CellList::build(const std::vector<glm::dvec3>& positions) {
  std::fill(start_.begin(), start_.end(), 0u);
  std::vector<std::uint32_t> cell(positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const auto c = cell_of(positions[i]);
    cell[i] = static_cast<std::uint32_t>(index(c[0], c[1], c[2]));
    ++start_[cell[i] + 1];
  }
  for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
  order_.resize(positions.size());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < positions.size(); ++i) order_[fill[cell[i]]++] = static_cast<std::uint32_t>(i);
}

}  // namespace sph
