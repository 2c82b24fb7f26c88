// The CPU CellList against brute force: for random and lattice states in 2D and 3D, with
// particles exactly on cell boundaries (and one float step either side), in the box's corners
// and outside the box, every particle's neighbour set (r < h) through the grid equals the set
// brute force finds, each candidate visited once. And the grid layout's float margin: the cell
// the GPU computes in float never puts two particles closer than h two cells apart, which a
// layout with cells exactly h wide does (shown, so the check is known to bite).
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include "core/cell_list.hpp"

namespace sph {
namespace {

struct Cloud {
  const char* label;
  int dimension;
  Box box;
  double h;
  std::vector<glm::dvec3> positions;
};

Box box_of(int dimension) {
  Box b{{-1.0, -0.5, -0.75}, {1.0, 0.5, 0.25}};
  if (dimension == 2) b.min.z = b.max.z = 0.0;
  return b;
}

// Uniform in the box, plus a few outside it (escaped particles clamp to the border cells).
Cloud random_cloud(int dimension, std::uint32_t seed) {
  Cloud c{"random", dimension, box_of(dimension), 0.1, {}};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = dimension == 2 ? 1500 : 3000;
  for (int i = 0; i < n; ++i) {
    glm::dvec3 p(0.0);
    // 2% of the particles up to 0.5 h outside the box.
    const double pad = i % 50 == 0 ? 0.05 : 0.0;
    for (int a = 0; a < dimension; ++a) p[a] = c.box.min[a] - pad + u(rng) * (c.box.max[a] - c.box.min[a] + 2 * pad);
    c.positions.push_back(p);
  }
  return c;
}

// Every point of a lattice whose spacing is half the cell width, so every other layer lies
// exactly on a cell boundary and the outermost on the box's faces, edges and corners; each point
// also nudged one double step either way across it. Pairs half a cell apart straddle every
// boundary.
Cloud boundary_lattice(int dimension) {
  Cloud c{"boundary lattice", dimension, box_of(dimension), 0.1, {}};
  const GridLayout g = grid_layout(c.box, dimension, c.h, std::uint64_t{1} << 31);
  const int zn = dimension == 3 ? 2 * g.dims[2] : 0;
  for (int z = 0; z <= zn; ++z)
    for (int y = 0; y <= 2 * g.dims[1]; ++y)
      for (int x = 0; x <= 2 * g.dims[0]; ++x) {
        const int k[3] = {x, y, z};
        glm::dvec3 p(0.0);
        for (int a = 0; a < dimension; ++a) p[a] = c.box.min[a] + k[a] * 0.5 * g.width[a];
        c.positions.push_back(p);
        if ((x + y + z) % 3 == 0) {
          glm::dvec3 up = p, down = p;
          for (int a = 0; a < dimension; ++a) {
            up[a] = std::nextafter(p[a], 1e9);
            down[a] = std::nextafter(p[a], -1e9);
          }
          c.positions.push_back(up);
          c.positions.push_back(down);
        }
      }
  // The box's corners exactly, and just beyond them.
  for (int corner = 0; corner < (1 << dimension); ++corner) {
    glm::dvec3 p(0.0), beyond(0.0);
    for (int a = 0; a < dimension; ++a) {
      const bool high = (corner >> a) & 1;
      p[a] = high ? c.box.max[a] : c.box.min[a];
      beyond[a] = p[a] + (high ? 0.3 : -0.3) * c.h;
    }
    c.positions.push_back(p);
    c.positions.push_back(beyond);
  }
  return c;
}

// A lattice of spacing h / 2 from the box's minimum: pairs at exactly h (not neighbours: r < h
// is strict) and at h up to rounding.
Cloud h_lattice(int dimension) {
  Cloud c{"h/2 lattice", dimension, box_of(dimension), 0.1, {}};
  const double dx = c.h / 2;
  const int zn = dimension == 3 ? 20 : 0;
  for (int z = 0; z <= zn; ++z)
    for (int y = 0; y <= 20; ++y)
      for (int x = 0; x <= 40; ++x) {
        glm::dvec3 p(c.box.min.x + x * dx, c.box.min.y + y * dx, dimension == 3 ? c.box.min.z + z * dx : 0.0);
        c.positions.push_back(p);
      }
  return c;
}

std::vector<Cloud> clouds() {
  std::vector<Cloud> out;
  for (int d : {2, 3}) {
    out.push_back(random_cloud(d, 7u + static_cast<std::uint32_t>(d)));
    out.push_back(boundary_lattice(d));
    out.push_back(h_lattice(d));
  }
  return out;
}

TEST(NeighborCellList, NeighbourSetsEqualBruteForce) {
  for (const Cloud& c : clouds()) {
    SCOPED_TRACE(::testing::Message() << c.label << " " << c.dimension << "D, N = " << c.positions.size());
    CellList grid(c.box, c.dimension, c.h, static_cast<std::int64_t>(c.positions.size()));
    grid.build(c.positions);
    const double h2 = c.h * c.h;
    std::size_t pairs = 0, mismatched = 0, on_boundary_pairs = 0;
    for (std::size_t i = 0; i < c.positions.size(); ++i) {
      std::vector<std::size_t> brute, through_grid, candidates;
      for (std::size_t j = 0; j < c.positions.size(); ++j) {
        const glm::dvec3 d = c.positions[i] - c.positions[j];
        if (glm::dot(d, d) < h2) brute.push_back(j);
      }
      grid.for_each_candidate(c.positions[i], [&](std::size_t j) {
        candidates.push_back(j);
        const glm::dvec3 d = c.positions[i] - c.positions[j];
        if (glm::dot(d, d) < h2) through_grid.push_back(j);
      });
      std::sort(candidates.begin(), candidates.end());
      EXPECT_EQ(std::adjacent_find(candidates.begin(), candidates.end()), candidates.end())
          << "particle " << i << ": a candidate visited twice";
      std::sort(through_grid.begin(), through_grid.end());
      if (through_grid != brute) ++mismatched;
      pairs += brute.size();
      // Pairs in different cells: the ones a wrong cell search would lose.
      for (std::size_t j : brute)
        if (grid.cell_of(c.positions[i]) != grid.cell_of(c.positions[j])) ++on_boundary_pairs;
    }
    EXPECT_EQ(mismatched, 0u) << "particles whose grid neighbour set differs from brute force";
    EXPECT_GT(on_boundary_pairs, pairs / 10) << "the cloud should test pairs across cell boundaries";
  }
}

TEST(NeighborCellList, LayoutCellsAreAtLeastTheCellSizeAndWithinTheBudget) {
  for (int d : {2, 3}) {
    const Box box = box_of(d);
    for (double h : {0.3, 0.1, 0.02, 0.0007}) {
      const GridLayout g = grid_layout(box, d, h, std::uint64_t{1} << 40);  // no cap here
      std::uint64_t cells = 1;
      for (int a = 0; a < d; ++a) {
        EXPECT_GE(g.width[a], h) << d << "D h " << h;
        // Not wastefully wide: the margin is a small fraction of a cell.
        // Not wastefully wide: one more cell would be narrower than h plus a 1% margin.
        const double extent = box.max[a] - box.min[a];
        EXPECT_LT(extent / (g.dims[static_cast<std::size_t>(a)] + 1), 1.01 * h) << d << "D h " << h;
        EXPECT_NEAR(g.width[a] * g.dims[static_cast<std::size_t>(a)], box.max[a] - box.min[a], 1e-12);
        cells *= static_cast<std::uint64_t>(g.dims[static_cast<std::size_t>(a)]);
      }
      EXPECT_EQ(g.cells, cells);
    }
    // A budget smaller than h asks for: cells grow, never below h, and the count fits.
    const GridLayout capped = grid_layout(box, d, 0.001, 5000);
    EXPECT_LE(capped.cells, 5000u);
    EXPECT_GT(capped.cells, 5000u / 4);
    for (int a = 0; a < d; ++a) EXPECT_GE(capped.width[a], 0.001);
  }
  // The paper's 2D box at h = 0.02: 2 / 0.02 = 100 cells would be exactly h wide; the float
  // margin makes it 99.
  const GridLayout paper = grid_layout(Box{{-1, -1, 0}, {1, 1, 0}}, 2, 0.02, std::uint64_t{1} << 31);
  EXPECT_EQ(paper.dims[0], 99);
  EXPECT_EQ(paper.dims[1], 99);
}

// The GPU's cell of x, computed as common.glsl's cell_coords does: in float.
int float_cell(float x, float box_min, float cell_inv, int dims) {
  const float f = (x - box_min) * cell_inv;
  if (!(f >= 0.0f)) return 0;
  return static_cast<int>(std::min(f, static_cast<float>(dims - 1)));
}

// How many of `trials` float pairs closer than h (as the float distance test sees it) land
// more than one cell apart with this many cells across the extent, near cell boundaries.
int split_pairs(double extent, double h, int dims, int trials, std::uint32_t seed) {
  const float box_min = -static_cast<float>(extent / 2);
  const float cell_inv = static_cast<float>(dims / extent);
  const float h2 = static_cast<float>(h * h);
  const double width = extent / dims;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> cell(1, dims - 3);
  std::uniform_real_distribution<double> jitter(-2e-6, 2e-6);
  int split = 0;
  for (int t = 0; t < trials; ++t) {
    // x_i just around a boundary, x_j just below h further: the worst case for rounding.
    const double b = static_cast<double>(box_min) + cell(rng) * width;
    const float xi = static_cast<float>(b + jitter(rng) * width);
    const float xj = static_cast<float>(static_cast<double>(xi) + h * (1.0 - std::abs(jitter(rng))));
    const float d = xi - xj;
    if (!(d * d < h2)) continue;
    if (std::abs(float_cell(xj, box_min, cell_inv, dims) - float_cell(xi, box_min, cell_inv, dims)) > 1) ++split;
  }
  return split;
}

TEST(NeighborCellList, FloatCellsNeverSplitNeighboursWithTheLayoutsMargin) {
  for (double cells_across : {50.0, 100.0, 1000.0, 2828.0, 6000.0}) {
    const double extent = 2.0, h = extent / cells_across;
    const GridLayout g = grid_layout(Box{{-1, -1, 0}, {1, 1, 0}}, 2, h, std::uint64_t{1} << 40);
    EXPECT_EQ(split_pairs(extent, h, g.dims[0], 200000, 11u), 0) << cells_across << " cells of h across";
  }
  // Cells exactly h wide (no margin) do split float neighbours: the margin is what prevents it.
  int split_without_margin = 0;
  for (double cells_across : {1000.0, 2828.0, 6000.0})
    split_without_margin += split_pairs(2.0, 2.0 / cells_across, static_cast<int>(cells_across), 200000, 11u);
  EXPECT_GT(split_without_margin, 0);
}

// The cell list is bounded by N, whatever the box or h: h = 1e-5 in a box 2e4 wide asked for
// 4e18 cells (clamped to 2^31: 8 GiB of cell starts for 100 particles, on every metrics check).
// The bounded grid still finds every neighbour brute force does.
TEST(NeighborCellList, AHugeBoxOrATinyHCostsCandidatesNotMemory) {
  const Box box{{-1e4, -1e4, 0.0}, {1e4, 1e4, 0.0}};
  const double h = 1e-5;
  std::vector<glm::dvec3> positions;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2e-5, 2e-5);
  for (int i = 0; i < 100; ++i) positions.push_back({u(rng), u(rng), 0.0});
  CellList grid(box, 2, h, 100);
  EXPECT_LE(grid.layout().cells, grid_max_cells(100));
  grid.build(positions);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    std::size_t brute = 0, found = 0;
    for (std::size_t j = 0; j < positions.size(); ++j) {
      const glm::dvec3 d = positions[i] - positions[j];
      if (glm::dot(d, d) < h * h) ++brute;
    }
    grid.for_each_candidate(positions[i], [&](std::size_t j) {
      const glm::dvec3 d = positions[i] - positions[j];
      if (glm::dot(d, d) < h * h) ++found;
    });
    EXPECT_EQ(found, brute) << "particle " << i;
  }
}

}  // namespace
}  // namespace sph
