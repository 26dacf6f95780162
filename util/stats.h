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

// The same quantile of the finite values of v, by selection instead of a full sort (v is reordered);
// O(n) on average, for quantiles taken often over many values.
inline double quantile_select(std::vector<double>& v, double p) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double h = (static_cast<double>(v.size()) - 1) * p;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(lo), v.end());
  const double a = v[lo];
  if (lo + 1 >= v.size()) return a;
  const double b = *std::min_element(v.begin() + static_cast<std::ptrdiff_t>(lo) + 1, v.end());  // order statistic lo + 1
  return a + (h - static_cast<double>(lo)) * (b - a);
}

// Over realisations (seeds): the median and the 2.5 and 97.5 % quantiles of the finite values of v, and
// how many there are; NaN where there is none (one value: all three are that value).
struct SeedInterval {
  double median = std::numeric_limits<double>::quiet_NaN(), lo = median, hi = median;
  int n = 0;
};
inline SeedInterval seed_interval(const std::vector<double>& v) {
  std::vector<double> f;
  for (double x : v)
    if (std::isfinite(x)) f.push_back(x);
  return {quantile(f, 0.5), quantile(f, 0.025), quantile(f, 0.975), static_cast<int>(f.size())};
}

// Quantile p of v (Hyndman-Fan type 7) with +inf allowed (e.g. "not reached": +inf once an order
// statistic it interpolates to is +inf); NaN dropped; NaN when nothing is left.
inline double quantile_with_inf(std::vector<double> v, double p) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double h = (static_cast<double>(v.size()) - 1) * p;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  const double w = h - static_cast<double>(lo);
  if (w == 0 || v[lo] == v[hi]) return v[lo];
  return std::isinf(v[hi]) ? v[hi] : v[lo] + w * (v[hi] - v[lo]);
}

// Two-sided Mann-Whitney U test (Wilcoxon rank-sum) of samples a and b, +inf allowed (a value beyond
// every finite one, e.g. "not reached"), NaN dropped. Ties get mid-ranks. The p-value is exact (every
// split of the pooled values into groups of the two sizes enumerated, P(|U - n_a n_b / 2| >= observed))
// when there are at most 200000 splits, else from the normal approximation with the tie correction and a
// continuity correction of 1/2. p = 1 when either sample is empty or every value is the same.
struct MannWhitney {
  double u = 0;      // U of sample a: pairs (a_i, b_j) with a_i > b_j, plus half the ties
  double p = 1;      // two-sided p-value
  bool exact = false;
  int n_a = 0, n_b = 0;
};
MannWhitney mann_whitney(const std::vector<double>& a, const std::vector<double>& b);

// Holm's step-down procedure: which of the hypotheses with these p-values are rejected at family-wise
// error rate alpha (Holm 1979), in the order of p.
std::vector<bool> holm_reject(const std::vector<double>& p, double alpha);

}  // namespace millviz
