#include "step_loop.h"

#include <algorithm>

#include "simulation.h"

namespace millviz {

Trigger Trigger::every(long period_steps) {
  Trigger t;
  t.period = period_steps;
  return t;
}

Trigger Trigger::at(std::vector<long> steps) {
  Trigger t;
  return std::move(t.also_at(steps));
}

Trigger Trigger::from_step(long first_step) {
  Trigger t;
  t.from = first_step;
  return t;
}

Trigger& Trigger::also_every(long period_steps) {
  period = period_steps;
  return *this;
}

Trigger& Trigger::also_at(const std::vector<long>& more) {
  steps.insert(steps.end(), more.begin(), more.end());
  std::sort(steps.begin(), steps.end());
  steps.erase(std::unique(steps.begin(), steps.end()), steps.end());
  return *this;
}

bool Trigger::fires(long step) const {
  if (step >= from) return true;
  if (period > 0 && step % period == 0) return true;
  return std::binary_search(steps.begin(), steps.end(), step);
}

std::size_t StepLoop::add(Trigger when, Observe what) {
  entries_.push_back({std::move(when), std::move(what)});
  return entries_.size() - 1;
}

void StepLoop::observe(const Simulation& sim) {
  const long st = sim.step_index();
  for (auto& e : entries_)
    if (e.when.fires(st)) e.what(sim);
}

void StepLoop::advance(Simulation& sim, long to_step, const std::function<void(Simulation&)>& before_step,
                       const std::function<void(long)>& after_step) {
  while (sim.step_index() < to_step) {
    if (before_step) before_step(sim);
    sim.step();  // velocity Verlet: kick-drift, neighbour decision, forces, kick (docs/model.md "Numerical scheme")
    observe(sim);
    if (after_step) after_step(sim.step_index());
  }
}

}  // namespace millviz
