// Mechanically activated self-sustaining reaction (paper Eqs. (2)-(3) and its two propagation rules;
// docs/model.md, reaction). The online implementation runs inside the step loop: ignition at the first
// ball-base impact after relaxation that compresses particles, Johnson-Mehl-Avrami kinetics per particle,
// propagation by surface gap and conversion window at every check.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "cell_grid.h"
#include "jmak.h"  // Eq. (2): jmak_alpha, jmak_time
#include "observers.h"
#include "simulation.h"

namespace millviz {

inline constexpr double kNever = std::numeric_limits<double>::infinity();  // [s] ignition time of a particle that never ignites

struct ReactionParams {
  double k_per_s = 684.5, n = 1.649;
  double d_ig_m = 7e-4;      // surface gap
  double alpha_min = 0.3;    // window [alpha_min, 1 - alpha_min]
  double t_relax_s = 0.137;  // no ignition before this time
  int check_interval_steps = 1;
  static ReactionParams from(const Scene& s);
};

// The first ignition (paper, Section 1.1): one particle drawn uniformly, with the seed, from all those
// compressed between the ball and a base (overlapping both) during the first such impact after the
// relaxation time, counting its steps at t >= t_relax; it ignites at the step the impact ends.
struct IgnitionEvent {
  int particle = -1;           // particle id
  double t_s = 0;              // [s] the impact's last step
  int wall = -1;               // base of the impact (0: base-, 1: base+)
  double impact_speed_m_s = 0;  // [m/s] ball speed towards that base when the impact opened
  int candidates = 0;          // particles compressed between ball and base during the impact
};

// What a reaction gave: ignition times and igniters per particle, from the online implementation or the
// replay (sim/replay.h); alpha and alpha_cum follow from them in closed form (Eqs. 2-3).
struct ReactionResult {
  ReactionParams p;
  int n = 0;
  std::vector<double> t_ig;      // [s] per id, +inf: never
  std::vector<int> igniter;      // per id, -1: first ignition or never
  std::vector<double> gap_m;     // [m] surface gap at ignition; empty when unknown (replay)
  std::vector<int> order;        // ids in ignition order (time, then id)
  IgnitionEvent first;
  bool ignited() const { return first.particle >= 0; }
  int ignited_count() const { return static_cast<int>(order.size()); }
  double alpha_cum(double t_s) const;  // Eq. (3)
  std::vector<double> alphas(double t_s) const;
  double last_window_close_s() const;  // after this no particle can ignite another
};

class OnlineReaction {
 public:
  OnlineReaction(const ReactionParams& p, int particle_count, double particle_radius_m, std::uint64_t seed);
  // `impacts` (observed at this step first) supplies the ignition candidates; without it only ignite() starts
  // the reaction.
  void after_step(const Simulation& sim, const ImpactLog* impacts);
  // Makes `id` the first reacting particle at t_s (hand-built scenarios and tests).
  void ignite(int id, double t_s);
  bool ignited() const { return first_.particle >= 0; }
  const IgnitionEvent& first_ignition() const { return first_; }
  int ignited_count() const { return n_ignited_; }
  const std::vector<double>& ignition_times() const { return t_ig_; }
  ReactionResult result() const;  // the state so far, with the gap at each ignition

 private:
  void ignite_first(const Simulation& sim, const ImpactLog* impacts);
  void propagate(const Simulation& sim);

  ReactionParams p_;
  int n_;
  double r_;
  std::uint64_t seed_;
  double tau_open_, tau_close_;  // window in time after ignition [s]
  std::vector<double> t_ig_;     // +inf: not ignited
  std::vector<int> igniter_;
  std::vector<double> gap_;
  std::vector<int> order_;       // ignited ids in ignition order
  int n_ignited_ = 0;
  IgnitionEvent first_;
  int pending_wall_ = -1;          // base of the first compressing impact after relaxation, while it lasts
  std::vector<int> pending_ids_;   // particles compressed during it so far (ascending)
  double pending_speed_m_s_ = 0;   // [m/s]
  // grid of the propagation check: the not-yet-reacting particles
  CellGrid grid_;
  std::vector<int> cell_of_;  // per id, -1: reacting (not in the grid)
  std::vector<double> px_, py_, pz_;
};

}  // namespace millviz
