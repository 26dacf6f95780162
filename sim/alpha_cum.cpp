#include "alpha_cum.h"

#include <algorithm>

namespace millviz {

AlphaCumCurve alpha_cum_curve(const ReactionResult& r, double grid_s, double t_stop_s) {
  AlphaCumCurve c;
  std::vector<double> sorted_tig;  // ignition order is time order
  for (int id : r.order) sorted_tig.push_back(r.t_ig[id]);
  for (long k = 0;; ++k) {
    const double t = k * grid_s;
    if (t > t_stop_s + 1e-12) break;
    const double ac = r.alpha_cum(t);  // Eq. (3)
    c.t_s.push_back(t);
    c.alpha_cum.push_back(ac);
    c.n_ignited.push_back(std::upper_bound(sorted_tig.begin(), sorted_tig.end(), t) - sorted_tig.begin());
    if (c.t01_s < 0 && ac >= 0.1) c.t01_s = t;
    if (c.t05_s < 0 && ac >= 0.5) c.t05_s = t;
    if (c.t09_s < 0 && ac >= 0.9) c.t09_s = t;
    c.final_alpha_cum = ac;
    if (ac >= kAlphaCumComplete) {
      c.t_complete_s = t;
      break;
    }
  }
  return c;
}

}  // namespace millviz
