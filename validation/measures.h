// The measurements behind the paper's claims (docs: validation/claims.h holds the claims that use them),
// as small functions of plain data so that each can be tested on hand-built input. Times in s, speeds in
// m/s, phases in half swings measured from an inversion point of the vial's swing.
#pragma once

#include <cstddef>
#include <vector>

namespace millviz {

// One closed ball-wall impact as impacts.csv records it.
struct WallImpact {
  double t_s = 0;                // [s] when it opened
  int wall = 0;                  // 0: base x = -L/2, 1: base x = +L/2, 2: lateral surface (the one wall encoding, sim/simulation.h)
  double speed_in_m_s = 0;       // [m/s] normal speed towards the wall at opening
  double speed_out_m_s = 0;      // [m/s] normal speed away from the wall at closing (NaN: not recorded)
  double ke_before_j = 0, ke_after_j = 0;  // [J] ball kinetic energy (vial frame) at opening and closing
};
inline bool is_base(int wall) { return wall == 0 || wall == 1; }

// The one rule for a main impact: a ball-base impact at or after t_from_s (the end of relaxation) arriving
// at a normal speed of at least v_min_m_s.
inline constexpr double kMainImpactSpeed = 0.5;  // [m/s]
bool is_main_impact(const WallImpact& im, double t_from_s, double v_min_m_s = kMainImpactSpeed);

// Main impacts counted as threshold crossings: every main impact, rebounds on the same base included.
int main_impacts_crossings(const std::vector<WallImpact>& impacts, double t_from_s, double v_min_m_s = kMainImpactSpeed);
// Main impacts counted as alternations between the two bases: a main impact counts only when it is on the
// other base than the last counted one (the first one counts), so rebounds on one base count once.
int main_impacts_alternations(const std::vector<WallImpact>& impacts, double t_from_s, double v_min_m_s = kMainImpactSpeed);

// Restitution of each main impact from the normal velocity at the wall, v_out / v_in [-] (impacts whose
// outgoing speed is not recorded are skipped), and from the kinetic energy, sqrt(KE_after / KE_before).
std::vector<double> restitution_normal(const std::vector<WallImpact>& impacts, double t_from_s);
std::vector<double> restitution_energy(const std::vector<WallImpact>& impacts, double t_from_s);

// Phase of time t within its half swing [0, 1): 0 at an inversion point (t = j T/2), 0.5 at the maximum
// vial velocity. half_period_s = T/2.
double half_swing_phase(double t_s, double half_period_s);

// Ignitions per phase bin of the half swing (bins of width 1/bins), of the times in t_ig_s except those
// equal to t_skip_s (the first ignition, which the ignition rule places, not the propagation).
std::vector<long> phase_histogram(const std::vector<double>& t_ig_s, double half_period_s, int bins, double t_skip_s);
// Centre of the fullest bin [half swings] (the first of equal bins); NaN when all are empty.
double peak_phase(const std::vector<long>& histogram);
// Share [-] of the ignitions (except t_skip_s) whose phase lies in the window [lo, hi) around an inversion,
// lo < 0 < hi allowed (lo = -0.1: a tenth of a half swing before the inversion); NaN when none.
double share_in_phase_window(const std::vector<double>& t_ig_s, double half_period_s, double lo, double hi, double t_skip_s);

// A series sampled in time (compactness.csv): the mean of the samples at or after t_from_s whose half-swing
// phase lies within +-width/2 of `phase` (phase folded into [0, 1)); NaN when none.
double phase_mean(const std::vector<double>& t_s, const std::vector<double>& value, double half_period_s, double t_from_s,
                  double phase, double width);

// Median over the samples at or after t_from_s of a series; NaN when none.
double median_after(const std::vector<double>& t_s, const std::vector<double>& value, double t_from_s);

// Median [s] over realisations of a time that some never reach (NaN or +inf: not reached, counted as later
// than every reached one); NaN when half or more never reach it.
double median_with_unreached(std::vector<double> t_s);

}  // namespace millviz
