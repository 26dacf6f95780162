#include "constants.h"
#include "measures.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "stats.h"

namespace millviz {

bool is_main_impact(const WallImpact& im, double t_from_s, double v_min_m_s) {
  return is_base(im.wall) && im.t_s >= t_from_s && im.speed_in_m_s >= v_min_m_s;
}

int main_impacts_crossings(const std::vector<WallImpact>& impacts, double t_from_s, double v_min_m_s) {
  return static_cast<int>(std::count_if(impacts.begin(), impacts.end(), [&](const WallImpact& im) { return is_main_impact(im, t_from_s, v_min_m_s); }));
}

int main_impacts_alternations(const std::vector<WallImpact>& impacts, double t_from_s, double v_min_m_s) {
  int n = 0, last = -1;
  for (const auto& im : impacts) {
    if (!is_main_impact(im, t_from_s, v_min_m_s) || im.wall == last) continue;
    ++n, last = im.wall;
  }
  return n;
}

std::vector<double> restitution_normal(const std::vector<WallImpact>& impacts, double t_from_s) {
  std::vector<double> e;
  for (const auto& im : impacts)
    if (is_main_impact(im, t_from_s) && std::isfinite(im.speed_out_m_s)) e.push_back(im.speed_out_m_s / im.speed_in_m_s);
  return e;
}

std::vector<double> restitution_energy(const std::vector<WallImpact>& impacts, double t_from_s) {
  std::vector<double> e;
  for (const auto& im : impacts)
    if (is_main_impact(im, t_from_s) && im.ke_before_j > 0) e.push_back(std::sqrt(std::max(0.0, im.ke_after_j / im.ke_before_j)));
  return e;
}

double half_swing_phase(double t_s, double half_period_s) {
  const double u = t_s / half_period_s;
  return u - std::floor(u);
}

std::vector<long> phase_histogram(const std::vector<double>& t_ig_s, double half_period_s, int bins, double t_skip_s) {
  std::vector<long> h(static_cast<std::size_t>(bins), 0);
  for (double t : t_ig_s) {
    if (!std::isfinite(t) || t == t_skip_s) continue;
    const int b = std::min(bins - 1, static_cast<int>(half_swing_phase(t, half_period_s) * bins));
    ++h[static_cast<std::size_t>(b)];
  }
  return h;
}

double peak_phase(const std::vector<long>& h) {
  if (h.empty() || *std::max_element(h.begin(), h.end()) == 0) return kNaN;
  const auto k = std::max_element(h.begin(), h.end()) - h.begin();
  return (static_cast<double>(k) + 0.5) / static_cast<double>(h.size());
}

double share_in_phase_window(const std::vector<double>& t_ig_s, double half_period_s, double lo, double hi, double t_skip_s) {
  long in = 0, all = 0;
  for (double t : t_ig_s) {
    if (!std::isfinite(t) || t == t_skip_s) continue;
    const double ph = half_swing_phase(t, half_period_s);
    ++all;
    in += (ph >= lo && ph < hi) || (ph - 1 >= lo && ph - 1 < hi);  // the window may reach back before the inversion
  }
  return all ? static_cast<double>(in) / static_cast<double>(all) : kNaN;
}

double phase_mean(const std::vector<double>& t_s, const std::vector<double>& value, double half_period_s, double t_from_s,
                  double phase, double width) {
  const double p = phase - std::floor(phase);
  double sum = 0;
  long n = 0;
  for (std::size_t k = 0; k < t_s.size() && k < value.size(); ++k) {
    if (t_s[k] < t_from_s) continue;
    double d = std::abs(half_swing_phase(t_s[k], half_period_s) - p);
    d = std::min(d, 1 - d);  // distance on the circle of phases
    if (d <= 0.5 * width) sum += value[k], ++n;
  }
  return n ? sum / static_cast<double>(n) : kNaN;
}

double median_after(const std::vector<double>& t_s, const std::vector<double>& value, double t_from_s) {
  std::vector<double> v;
  for (std::size_t k = 0; k < t_s.size() && k < value.size(); ++k)
    if (t_s[k] >= t_from_s) v.push_back(value[k]);
  return quantile(v, 0.5);
}

double median_with_unreached(std::vector<double> t_s) {
  if (t_s.empty()) return kNaN;
  for (double& t : t_s)
    if (!std::isfinite(t)) t = std::numeric_limits<double>::infinity();
  std::sort(t_s.begin(), t_s.end());
  const std::size_t n = t_s.size();
  const double m = n % 2 ? t_s[n / 2] : 0.5 * (t_s[n / 2 - 1] + t_s[n / 2]);
  return std::isfinite(m) ? m : kNaN;
}

}  // namespace millviz
