// The replay (docs/outputs.md "Trajectory cache, reaction replay and resumption"): the earliest-arrival computation over a
// trajectory's proximity log that gives, for the trajectory's check schedule, exactly the ignition times of
// the online reaction (paper Eqs. 2-3 and its two rules; DESIGN "One-way coupling").
#pragma once

#include <string>
#include <vector>

#include "reaction.h"
#include "trajectory.h"

namespace millviz {

struct ReplayOutcome {
  ReactionResult result;
  // Step at which the online run's mechanics would stop (every particle ignited, or no reacting particle
  // left in its window); -1 when the trajectory ends before that is decided.
  long end_step = -1;
  bool log_sufficient = true;  // false: the proximity log starts after this parameter set's first ignition
};

// `max_step` >= 0: use the trajectory only up to that step (a run whose horizon ends before the cached
// trajectory does gets the result it would get from a trajectory of its own length).
ReplayOutcome replay_reaction(const Trajectory& tr, const ReactionParams& p, double dt_s, std::uint64_t seed,
                              long max_step = -1);

}  // namespace millviz
