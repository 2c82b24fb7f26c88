#include "core/cell_list.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/format.hpp"

namespace sph {

// Float rounding of the GPU's cell computation f = (x - box_min) * (dims / extent): the
// subtraction, the rounded reciprocal and the product each err by at most 2^-24 relative, so f is
// off by at most ~3 * 2^-24 * dims cells, and the difference of two particles' f by twice that.
// Two particles closer than h then land at most one cell apart when the cells are wider than h by
// a relative margin above 6 * 2^-24 * (dims + 1); 16 * 2^-24 * (dims + 2) leaves a factor of two
// and more. (At the paper's 100 cells across: 1e-4; at 2828 cells across: 2.7e-3.)
double float_margin(double cells_across) { return 16.0 * std::ldexp(1.0, -24) * (cells_across + 2.0); }

GridLayout grid_layout(const Box& box, int dimension, double min_cell_size, std::uint64_t max_cells) {
  if (!(min_cell_size > 0.0) || !std::isfinite(min_cell_size))
    throw InvalidInput(cat("the neighbour grid needs a positive cell size (got ", min_cell_size, ")"));
  max_cells = std::max<std::uint64_t>(max_cells, 1);
  double size = min_cell_size;
  for (;;) {
    GridLayout g;
    long double cells = 1.0L;
    for (int a = 0; a < dimension; ++a) {
      const double extent = box.max[a] - box.min[a];
      const double across = extent / size;
      const double wide = size * (1.0 + float_margin(across));
      // Clamped before the cast: a tiny h in a huge box must not overflow int.
      const double d = std::clamp(std::floor(extent / wide), 1.0, 1.0e9);
      g.dims[static_cast<std::size_t>(a)] = static_cast<int>(d);
      g.width[a] = extent / d;
      cells *= static_cast<long double>(d);
    }
    if (cells <= static_cast<long double>(max_cells)) {
      g.cells = static_cast<std::uint64_t>(cells);
      return g;
    }
    // Too many cells: grow them evenly on every axis until the count fits (then re-check, since
    // floor() may leave a few too many).
    size *= std::pow(static_cast<double>(cells / static_cast<long double>(max_cells)), 1.0 / dimension) * (1.0 + 1e-6);
  }
}

std::uint64_t grid_max_cells(std::int64_t particles) {
  // Typical scenes need 0.5 (2D dam break) to 2 (3D dam break) cells per particle; 8 per particle
  // plus a floor for small N leaves every built-in scene at cell size ~h, and bounds the memory
  // (4 bytes a cell) of a scene whose box dwarfs its fluid.
  return 8 * static_cast<std::uint64_t>(std::max<std::int64_t>(particles, 0)) + (std::uint64_t{1} << 16);
}

CellList::CellList(const Box& box, int dimension, double cell_size, std::int64_t particles)
    : box_(box), dimension_(dimension), layout_(grid_layout(box, dimension, cell_size, grid_max_cells(particles))) {
  start_.assign(layout_.cells + 1, 0);
}

std::array<int, 3> CellList::cell_of(const glm::dvec3& p) const {
  std::array<int, 3> c{0, 0, 0};
  for (int a = 0; a < dimension_; ++a) {
    // Outside the box clamps to the border cells, so escaped particles are still found (a
    // neighbour of a clamped particle is within h of the border cell, hence in the cells around it).
    const double f = std::floor((p[a] - box_.min[a]) / layout_.width[a]);
    c[static_cast<std::size_t>(a)] =
        std::isfinite(f) ? static_cast<int>(std::clamp(f, 0.0, static_cast<double>(layout_.dims[static_cast<std::size_t>(a)] - 1)))
                         : 0;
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
