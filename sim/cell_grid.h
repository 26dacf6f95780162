// A dense grid of cubic cells over a box, filled by a counting sort (x fastest, bodies in ascending index
// within a cell). One type serves the engine's neighbour list (Simulation::build_neighbours) and the
// online reaction's propagation check (OnlineReaction::propagate); the proximity log (ProximityRecorder)
// sweeps it to build its candidate pairs. Positions outside the box fall in its edge cells: clamping keeps two
// bodies closer than a cell edge in cells at most one apart along every axis, so no query misses them.
#pragma once

#include <algorithm>
#include <array>
#include <vector>

namespace millviz {

class CellGrid {
 public:
  CellGrid() = default;
  // Cells of edge `cell_m` [m], `n` per axis, the first starting at `lo_m` [m].
  CellGrid(std::array<double, 3> lo_m, double cell_m, std::array<int, 3> n);
  // Cells of edge at least `min_cell_m` [m] covering [lo_m, hi_m] (with a relative margin of 1e-9 so
  // that rounding cannot put two bodies min_cell_m apart two cells apart), at most about `max_cells`
  // cells (larger cells beyond that).
  static CellGrid covering(std::array<double, 3> lo_m, std::array<double, 3> hi_m, double min_cell_m,
                           long max_cells);

  long cell_count() const { return static_cast<long>(n_[0]) * n_[1] * n_[2]; }
  double cell_m() const { return cell_m_; }
  const std::array<double, 3>& lo_m() const { return lo_; }  // [m] the first cell's low corner
  const std::array<int, 3>& dims() const { return n_; }      // cells per axis

  // Where a body sits: its cell, and the lowest cell of the 2x2x2 block of cells nearest to it (the
  // lower neighbour along an axis when the body is in the lower half of its cell).
  struct Place {
    int cell = 0, octant = 0;
  };
  Place place(double x, double y, double z) const {
    const double fx = coord(x, 0), fy = coord(y, 1), fz = coord(z, 2);
    const int cx = static_cast<int>(fx), cy = static_cast<int>(fy), cz = static_cast<int>(fz);
    const int ox = std::max(cx - (fx - cx < 0.5 ? 1 : 0), 0);
    const int oy = std::max(cy - (fy - cy < 0.5 ? 1 : 0), 0);
    const int oz = std::max(cz - (fz - cz < 0.5 ? 1 : 0), 0);
    return {index(cx, cy, cz), index(ox, oy, oz)};
  }
  int cell_at(double x, double y, double z) const { return place(x, y, z).cell; }

  // Counting sort of bodies 0..n-1 by cell_of[i] (negative: left out); ascending index within a cell.
  void sort(const std::vector<int>& cell_of);
  // Bodies in cell order (the order of the last sort).
  const std::vector<int>& order() const { return order_; }
  // The first place in order() of cell c's bodies (c from 0 to cell_count(): the end).
  int cell_start(long c) const { return start_[static_cast<std::size_t>(c)]; }
  // The cell at integer coordinates (cx, cy, cz), x fastest.
  int index(int cx, int cy, int cz) const { return (cz * n_[1] + cy) * n_[0] + cx; }

  // Calls f(begin, end) for the places [begin, end) in order() of the bodies of the 2x2x2 cells from
  // `octant` (Place::octant): per (z, y) row the two cells along x are adjacent in the sorted order, so
  // four contiguous ranges. Enough for every body within half a cell edge of the body placed there.
  template <class F>
  void for_each_range_in_octant(int octant, F&& f) const {
    const int nx = n_[0], ny = n_[1];
    const int ncell = static_cast<int>(cell_count());
    for (int dz = 0; dz <= 1; ++dz)
      for (int dy = 0; dy <= 1; ++dy) {
        const int c = octant + (dz * ny + dy) * nx;
        if (c >= ncell) continue;  // a clamped body past the last row: nothing lies beyond
        f(start_[c], start_[c + 2]);  // cells c and c + 1 (x)
      }
  }
  // Calls f(j) for the bodies of the 3x3x3 cells around `cell` (clipped at the grid's faces): every body
  // within one cell edge of a body in `cell`.
  template <class F>
  void for_each_near(int cell, F&& f) const {
    for_each_within(cell, 1, f);
  }
  // Calls f(j) for the bodies of the (2 rings + 1)^3 cells around `cell` (clipped at the grid's faces):
  // every body within `rings` cell edges of a body in `cell`.
  template <class F>
  void for_each_within(int cell, int rings, F&& f) const {
    const int nx = n_[0], ny = n_[1], nz = n_[2];
    const int cx = cell % nx, cy = (cell / nx) % ny, cz = cell / (nx * ny);
    for (int z = std::max(0, cz - rings); z <= std::min(nz - 1, cz + rings); ++z)
      for (int y = std::max(0, cy - rings); y <= std::min(ny - 1, cy + rings); ++y) {
        const int x0 = std::max(0, cx - rings), x1 = std::min(nx - 1, cx + rings);
        for (int k = start_[index(x0, y, z)], e = start_[index(x1, y, z) + 1]; k < e; ++k) f(order_[k]);
      }
  }

 private:
  // Fractional cell coordinate along an axis, clamped into the grid.
  double coord(double v, int axis) const { return std::clamp((v - lo_[axis]) * inv_, 0.0, n_[axis] - 1e-9); }

  std::array<double, 3> lo_{0, 0, 0};  // [m]
  double cell_m_ = 1, inv_ = 1;        // [m], [1/m]
  std::array<int, 3> n_{1, 1, 1};
  std::vector<int> start_;  // first sorted position of each cell; two entries past the last cell
  std::vector<int> rank_;   // per body: rank within its cell
  std::vector<int> order_;  // bodies in cell order
};

}  // namespace millviz
