// Small statistics over realisations (ensembles, bands).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace millviz {

// Empirical quantile p in [0, 1] of the finite values of v, linear between order statistics
// (Hyndman-Fan type 7, as R's default); NaN when v has no finite value.
inline double quantile(std::vector<double> v, double p) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double h = (static_cast<double>(v.size()) - 1) * p;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace millviz
