// Two-sample tests over seeds (util/stats.h): Mann-Whitney U, Holm's multiple-comparison rule.
#include "stats.h"

#include <numeric>

namespace millviz {

namespace {
// Mid-ranks (1-based) of v, ties sharing the mean of their ranks; +inf ranks above every finite value.
std::vector<double> mid_ranks(const std::vector<double>& v) {
  std::vector<std::size_t> o(v.size());
  std::iota(o.begin(), o.end(), std::size_t{0});
  std::sort(o.begin(), o.end(), [&](std::size_t i, std::size_t j) { return v[i] < v[j]; });
  std::vector<double> r(v.size());
  for (std::size_t k = 0; k < o.size();) {
    std::size_t e = k;
    while (e + 1 < o.size() && v[o[e + 1]] == v[o[k]]) ++e;
    for (std::size_t m = k; m <= e; ++m) r[o[m]] = 0.5 * static_cast<double>(k + e) + 1;
    k = e + 1;
  }
  return r;
}

double binomial(int n, int k) {
  double c = 1;
  for (int i = 1; i <= k; ++i) c = c * (n - k + i) / i;
  return c;
}

// Exact two-sided p: the share of the splits of `ranks` into n_a and the rest whose rank sum of the first
// group is at least as far from its mean as `w_obs`.
double exact_p(const std::vector<double>& ranks, int n_a, double w_obs) {
  const int n = static_cast<int>(ranks.size());
  const double mean = 0.5 * n_a * (n + 1), dev = std::abs(w_obs - mean) - 1e-9;
  std::vector<int> pick(static_cast<std::size_t>(n_a));
  std::iota(pick.begin(), pick.end(), 0);
  long total = 0, extreme = 0;
  for (;;) {
    double w = 0;
    for (int i : pick) w += ranks[static_cast<std::size_t>(i)];
    ++total;
    extreme += std::abs(w - mean) >= dev;
    int k = n_a - 1;  // the next combination in lexicographic order
    while (k >= 0 && pick[static_cast<std::size_t>(k)] == n - n_a + k) --k;
    if (k < 0) break;
    ++pick[static_cast<std::size_t>(k)];
    for (int m = k + 1; m < n_a; ++m) pick[static_cast<std::size_t>(m)] = pick[static_cast<std::size_t>(m - 1)] + 1;
  }
  return static_cast<double>(extreme) / static_cast<double>(total);
}
}  // namespace

MannWhitney mann_whitney(const std::vector<double>& a_in, const std::vector<double>& b_in) {
  MannWhitney t;
  std::vector<double> pooled;
  for (double x : a_in)
    if (!std::isnan(x)) pooled.push_back(x), ++t.n_a;
  for (double x : b_in)
    if (!std::isnan(x)) pooled.push_back(x), ++t.n_b;
  if (t.n_a == 0 || t.n_b == 0) return t;
  const std::vector<double> r = mid_ranks(pooled);
  double w = 0;  // rank sum of a
  for (int i = 0; i < t.n_a; ++i) w += r[static_cast<std::size_t>(i)];
  t.u = w - 0.5 * t.n_a * (t.n_a + 1.0);
  const double n = t.n_a + t.n_b, mean_u = 0.5 * t.n_a * t.n_b;
  double ties = 0;  // sum of (t^3 - t) over tie groups
  std::vector<double> s = pooled;
  std::sort(s.begin(), s.end());
  for (std::size_t k = 0; k < s.size();) {
    std::size_t e = k;
    while (e + 1 < s.size() && s[e + 1] == s[k]) ++e;
    const double g = static_cast<double>(e - k + 1);
    ties += g * g * g - g;
    k = e + 1;
  }
  const double var = t.n_a * t.n_b / 12.0 * ((n + 1) - ties / (n * (n - 1)));
  if (var <= 0) return t;  // every value the same
  if (binomial(t.n_a + t.n_b, t.n_a) <= 200000) {
    t.exact = true;
    t.p = exact_p(r, t.n_a, w);
    return t;
  }
  const double z = std::max(0.0, std::abs(t.u - mean_u) - 0.5) / std::sqrt(var);
  t.p = std::min(1.0, std::erfc(z / std::sqrt(2.0)));  // 2 (1 - Phi(z))
  return t;
}

std::vector<bool> holm_reject(const std::vector<double>& p, double alpha) {
  std::vector<std::size_t> o(p.size());
  std::iota(o.begin(), o.end(), std::size_t{0});
  std::stable_sort(o.begin(), o.end(), [&](std::size_t i, std::size_t j) { return p[i] < p[j]; });
  std::vector<bool> reject(p.size(), false);
  const double m = static_cast<double>(p.size());
  for (std::size_t k = 0; k < o.size(); ++k) {
    if (!(p[o[k]] <= alpha / (m - static_cast<double>(k)))) break;  // the first acceptance stops the procedure
    reject[o[k]] = true;
  }
  return reject;
}

}  // namespace millviz
