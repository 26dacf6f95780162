// The one step loop: advance the engine, then run the observers whose trigger fires at the new step
// (HOOMD-blue gates its analyzers the same way). Every command that steps the engine (the trajectory
// recorder, `millviz convergence`, `millviz bench`) goes through it.
#pragma once

#include <functional>
#include <limits>
#include <vector>

namespace millviz {

class Simulation;

// When an observer runs, on the integer step counter (t = step dt). A trigger fires at a step when any
// of its parts does: a period, a list of steps, or every step from a first one on.
struct Trigger {
  long period = 0;                                 // > 0: fires at every multiple of `period`
  std::vector<long> steps;                         // fires at these steps (kept sorted)
  long from = std::numeric_limits<long>::max();    // fires at every step >= from

  static Trigger always() { return from_step(std::numeric_limits<long>::min()); }
  static Trigger never() { return {}; }
  static Trigger every(long period_steps);
  static Trigger at(std::vector<long> steps);
  static Trigger from_step(long first_step);
  Trigger& also_every(long period_steps);
  Trigger& also_at(const std::vector<long>& more);

  bool fires(long step) const;
};

class StepLoop {
 public:
  using Observe = std::function<void(const Simulation&)>;
  // Observers run in the order they were added; returns a handle for retrigger().
  std::size_t add(Trigger when, Observe what);
  void retrigger(std::size_t handle, Trigger when) { entries_.at(handle).when = std::move(when); }
  const Trigger& trigger(std::size_t handle) const { return entries_.at(handle).when; }

  // Runs the observers due at the engine's current step (the start of a run, before any step).
  void observe(const Simulation& sim);
  // Steps `sim` until its step index is `to_step`: before_step(sim), one step, the due observers,
  // then after_step(step) (progress lines).
  void advance(Simulation& sim, long to_step, const std::function<void(Simulation&)>& before_step = {},
               const std::function<void(long)>& after_step = {});

 private:
  struct Entry {
    Trigger when;
    Observe what;
  };
  std::vector<Entry> entries_;
};

}  // namespace millviz
