#include "cell_grid.h"

#include <cmath>

namespace millviz {

CellGrid::CellGrid(std::array<double, 3> lo_m, double cell_m, std::array<int, 3> n)
    : lo_(lo_m), cell_m_(cell_m), inv_(1.0 / cell_m), n_(n) {
  start_.assign(cell_count() + 2, 0);
}

CellGrid CellGrid::covering(std::array<double, 3> lo_m, std::array<double, 3> hi_m, double min_cell_m,
                            long max_cells) {
  double cell = min_cell_m * (1 + 1e-9);
  const double limit = static_cast<double>(std::max(max_cells, 1L));
  double len[3], total = 1;
  for (int a = 0; a < 3; ++a) {
    len[a] = std::max(hi_m[a] - lo_m[a], 0.0);
    total *= std::max(1.0, std::ceil(len[a] / cell));
  }
  for (int pass = 0; pass < 8 && total > limit; ++pass) {  // coarser cells until the grid fits
    cell *= std::cbrt(total / limit) * 1.001;
    total = 1;
    for (int a = 0; a < 3; ++a) total *= std::max(1.0, std::ceil(len[a] / cell));
  }
  std::array<int, 3> n{1, 1, 1};
  for (int a = 0; a < 3; ++a) n[a] = static_cast<int>(std::min(std::max(1.0, std::ceil(len[a] / cell)), limit));
  return CellGrid(lo_m, cell, n);
}

void CellGrid::sort(const std::vector<int>& cell_of) {
  const int n = static_cast<int>(cell_of.size());
  const long ncell = cell_count();
  std::fill(start_.begin(), start_.end(), 0);
  rank_.resize(n);
  for (int i = 0; i < n; ++i)
    if (cell_of[i] >= 0) rank_[i] = start_[cell_of[i] + 1]++;  // rank within the cell
  for (long c = 0; c <= ncell; ++c) start_[c + 1] += start_[c];
  order_.resize(start_[ncell]);
  for (int i = 0; i < n; ++i)
    if (cell_of[i] >= 0) order_[start_[cell_of[i]] + rank_[i]] = i;
}

}  // namespace millviz
