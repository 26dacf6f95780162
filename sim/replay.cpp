#include "replay.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <cstdint>
#include <queue>
#include <stdexcept>
#include <sstream>

#include "rng.h"

namespace millviz {


namespace {

auto step_time(double dt) {
  return [dt](long step) { return static_cast<double>(step) * dt; };  // t = step dt, as the engine
}

// 1. First ignition (IgnitionEvent): the first impact with a base that compresses particles at
// t >= t_relax (base- before base+ at one step); one of all the particles it compresses from then on is
// drawn with the scene's seed at the step it ends, as OnlineReaction::ignite_first. Returns that step, -1
// if the impact has not ended by the horizon (or there is none).
long first_ignition(const Trajectory& tr, const ReactionParams& p, double dt, std::uint64_t seed, long horizon,
                    ReactionResult& R) {
  const auto t_of = step_time(dt);
  const auto& cands = tr.candidates();
  std::size_t k = 0;
  while (k < cands.size() && cands[k].step <= horizon && !(t_of(cands[k].step) >= p.t_relax_s)) ++k;
  if (k == cands.size() || cands[k].step > horizon) return -1;
  const CandidateRecord& c0 = cands[k];
  long end = -1;  // the step the impact ends: the first step after c0 at which the ball has left that base
  for (const auto& im : tr.impacts())
    if (im.wall == c0.wall && im.t_start_s <= t_of(c0.step) && t_of(c0.step) <= im.t_end_s) end = std::lround(im.t_end_s / dt);
  if (end < 0 || end > horizon) return -1;
  std::vector<int> ids, merged;
  for (; k < cands.size() && cands[k].step <= end; ++k) {
    if (cands[k].wall != c0.wall) continue;
    merged.clear();
    std::set_union(ids.begin(), ids.end(), cands[k].ids.begin(), cands[k].ids.end(), std::back_inserter(merged));
    ids.swap(merged);
  }
  const auto pick = random_below(ids.size(), RngStream::Ignition, seed, static_cast<std::uint64_t>(end));
  R.first.particle = ids[pick];
  R.first.t_s = t_of(end);
  R.first.wall = c0.wall;
  R.first.candidates = static_cast<int>(ids.size());
  R.first.impact_speed_m_s = c0.speed_m_s;
  return end;
}

// The proximity intervals of d_ig as adjacency per particle (compressed rows, both directions), read
// from the log without copying it; steps as 32-bit.
struct Adjacency {
  struct Arc {
    std::int32_t other, first, last;
  };
  std::vector<std::int64_t> head;  // arcs of particle i: [head[i], head[i + 1])
  std::vector<Arc> arcs;
};
Adjacency adjacency(const Trajectory& tr, double d_ig_m, int n, long horizon) {
  if (horizon > std::numeric_limits<std::int32_t>::max())
    throw std::runtime_error("replay supports trajectories of up to 2^31 steps");
  Adjacency g;
  auto& head = g.head;
  head.assign(n + 1, 0);
  tr.for_each_proximity(d_ig_m, [&](const ProximityInterval& v) {
    if (v.first <= horizon) ++head[v.i + 1], ++head[v.j + 1];
  });
  for (int k = 0; k < n; ++k) head[k + 1] += head[k];
  g.arcs.resize(static_cast<std::size_t>(head[n]));
  std::vector<std::int64_t> fill(head.begin(), head.end() - 1);
  tr.for_each_proximity(d_ig_m, [&](const ProximityInterval& v) {
    if (v.first > horizon) return;
    const auto a = static_cast<std::int32_t>(v.first), b = static_cast<std::int32_t>(std::min<long>(v.last, horizon));
    g.arcs[static_cast<std::size_t>(fill[v.i]++)] = {v.j, a, b};
    g.arcs[static_cast<std::size_t>(fill[v.j]++)] = {v.i, a, b};
  });
  return g;
}

// 2. Earliest arrival over the adjacency, in order of ignition step: particle i ignites j at the first
// check inside i's window [t_ig + tau(alpha_min), t_ig + tau(1 - alpha_min)] (Eq. 2 inverted) at which
// the pair is in range. Returns the ignition step per particle (-1: never).
std::vector<long> earliest_arrival(const Adjacency& g, const ReactionParams& p, double dt, long s0, int n,
                                   ReactionResult& R) {
  const auto t_of = step_time(dt);
  const double tau_open = jmak_time(p.k_per_s, p.n, p.alpha_min);
  const double tau_close = jmak_time(p.k_per_s, p.n, 1.0 - p.alpha_min);
  const long ci = p.check_interval_steps;
  std::vector<long> best(n, std::numeric_limits<long>::max());
  std::vector<int> best_by(n, -1);
  std::vector<long> s_ig(n, -1);
  using Key = std::pair<long, int>;  // (step, id): earlier step first, then lower id
  std::priority_queue<Key, std::vector<Key>, std::greater<Key>> q;
  best[R.first.particle] = s0;
  q.push({s0, R.first.particle});
  auto in_window = [&](long c, long si) {
    const double tau = t_of(c) - t_of(si);  // as OnlineReaction::propagate: t - t_ig
    return tau >= tau_open && tau <= tau_close;
  };
  while (!q.empty()) {
    const auto [si, i] = q.top();
    q.pop();
    if (s_ig[i] >= 0 || si != best[i]) continue;
    s_ig[i] = si;
    R.order.push_back(i);
    R.igniter[i] = best_by[i];
    // i's checks: steps c > si with c % ci == 0 inside its window; the first one after tau_open
    long c0 = si + 1;
    const long guess = static_cast<long>(std::floor((t_of(si) + tau_open) / dt)) - 2;
    c0 = std::max(c0, guess);
    c0 += (ci - c0 % ci) % ci;
    while (!in_window(c0, si) && t_of(c0) - t_of(si) < tau_open) c0 += ci;
    if (!in_window(c0, si)) continue;  // empty window on the schedule
    for (std::int64_t a = g.head[i]; a < g.head[i + 1]; ++a) {
      const Adjacency::Arc& e = g.arcs[static_cast<std::size_t>(a)];
      const int j = e.other;
      if (s_ig[j] >= 0) continue;
      long c = std::max(c0, static_cast<long>(e.first));
      c += (ci - c % ci) % ci;
      if (c > e.last || !in_window(c, si)) continue;
      if (c < best[j] || (c == best[j] && i < best_by[j])) {
        best[j] = c;
        best_by[j] = i;
        q.push({c, j});
      }
    }
  }
  return s_ig;
}

// 3. Where the online run would stop: the step of the last ignition when every particle reacts, else
// the first step after the last window closes; -1 when that is past the horizon or never (alpha_min = 0).
long mechanics_end(const ReactionResult& R, const std::vector<long>& s_ig, double dt, long horizon) {
  const auto t_of = step_time(dt);
  long last_ig = 0;
  for (int id : R.order) last_ig = std::max(last_ig, s_ig[id]);
  long e;
  if (R.ignited_count() == R.n) {
    e = last_ig;
  } else if (!std::isfinite(R.last_window_close_s())) {
    return -1;  // alpha_min = 0: a window never closes, the run goes on to its horizon
  } else {
    const double L = R.last_window_close_s();
    e = std::max(last_ig, static_cast<long>(std::floor(L / dt)) - 1);
    while (!(t_of(e) > L)) ++e;
  }
  return e <= horizon ? e : -1;
}

}  // namespace

ReplayOutcome replay_reaction(const Trajectory& tr, const ReactionParams& p, double dt, std::uint64_t seed,
                              long max_step) {
  ReplayOutcome out;
  ReactionResult& R = out.result;
  const int n = tr.simulation().particle_count();
  R.p = p;
  R.n = n;
  R.t_ig.assign(n, kNever);
  R.igniter.assign(n, -1);
  const long horizon = max_step >= 0 ? std::min(tr.steps(), max_step) : tr.steps();
  const long s0 = first_ignition(tr, p, dt, seed, horizon, R);
  if (s0 < 0) return out;  // not ignited within the trajectory
  if (tr.proximity_start_step() < 0 || tr.proximity_start_step() > s0 + 1) {
    out.log_sufficient = false;
    return out;
  }
  const std::vector<long> s_ig = earliest_arrival(adjacency(tr, p.d_ig_m, n, horizon), p, dt, s0, n, R);
  for (int id : R.order) R.t_ig[id] = static_cast<double>(s_ig[id]) * dt;  // every arc ends by the horizon, so every ignition does
  out.end_step = mechanics_end(R, s_ig, dt, horizon);
  return out;
}

}  // namespace millviz
