// alpha_cum(t) on a uniform grid and its milestones (paper Eq. 3: alpha_cum = (1/N_p) sum_i alpha_i),
// from the ignition times of a reaction result. The run's CSV, its manifest, Table 1 and the figures
// all take their t(alpha_cum = 0.1, 0.5, 0.9) from here.
#pragma once

#include <vector>

#include "reaction.h"

namespace millviz {

inline constexpr double kAlphaCumComplete = 1.0 - 1e-6;  // alpha_cum at which a reaction run is complete [-]

struct AlphaCumCurve {
  std::vector<double> t_s;        // [s] grid k * grid_s
  std::vector<double> alpha_cum;  // [-] Eq. (3) at t_s
  std::vector<long> n_ignited;    // particles ignited at or before t_s
  double t01_s = -1, t05_s = -1, t09_s = -1;  // [s] first grid time with alpha_cum >= 0.1, 0.5, 0.9 (-1: not reached)
  double t_complete_s = -1;       // [s] first grid time with alpha_cum >= kAlphaCumComplete (-1: not reached)
  double final_alpha_cum = 0;     // [-] at the last grid time
};

// The grid runs from 0 to t_stop_s (inclusive, within 1e-12 s) and stops early at completion.
AlphaCumCurve alpha_cum_curve(const ReactionResult& r, double grid_s, double t_stop_s);

}  // namespace millviz
