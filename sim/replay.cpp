#include "replay.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdint>
#include <queue>
#include <stdexcept>
#include <sstream>

#include "rng.h"

namespace millviz {

namespace {
constexpr double kNever = std::numeric_limits<double>::infinity();
}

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
  auto t_of = [&](long step) { return static_cast<double>(step) * dt; };  // t = step dt, as the engine

  // 1. First ignition: the first step at t >= t_relax with particles compressed between ball and a base
  // (base- before base+), one of them chosen with the scene's seed (as OnlineReaction::ignite_first).
  long s0 = -1;
  for (const auto& c : tr.candidates()) {
    if (c.step > horizon) break;
    if (!(t_of(c.step) >= p.t_relax_s)) continue;
    if (s0 >= 0 && c.step != s0) break;
    if (s0 >= 0) continue;  // base+ record of the same step: base- was first
    s0 = c.step;
    const auto pick = random_below(c.ids.size(), RngStream::Ignition, seed, static_cast<std::uint64_t>(c.step));
    R.first.particle = c.ids[pick];
    R.first.t_s = t_of(c.step);
    R.first.wall = c.wall;
    R.first.candidates = static_cast<int>(c.ids.size());
    R.first.impact_speed_m_s = c.speed_m_s;
  }
  if (s0 < 0) return out;  // not ignited within the trajectory
  if (tr.proximity_start_step() < 0 || tr.proximity_start_step() > s0 + 1) {
    out.log_sufficient = false;
    return out;
  }

  // 2. Earliest arrival over the proximity intervals of d_ig (both directions), in order of ignition step.
  // Adjacency per particle (compressed rows), read from the log without copying it; steps as 32-bit.
  if (horizon > std::numeric_limits<std::int32_t>::max())
    throw std::runtime_error("replay supports trajectories of up to 2^31 steps");
  std::vector<std::int64_t> head(n + 1, 0);
  tr.for_each_proximity(p.d_ig_m, [&](const ProximityInterval& v) {
    if (v.first <= horizon) ++head[v.i + 1], ++head[v.j + 1];
  });
  for (int k = 0; k < n; ++k) head[k + 1] += head[k];
  struct Arc {
    std::int32_t other, first, last;
  };
  std::vector<Arc> arcs(static_cast<std::size_t>(head[n]));
  std::vector<std::int64_t> fill(head.begin(), head.end() - 1);
  tr.for_each_proximity(p.d_ig_m, [&](const ProximityInterval& v) {
    if (v.first > horizon) return;
    const auto a = static_cast<std::int32_t>(v.first), b = static_cast<std::int32_t>(std::min<long>(v.last, horizon));
    arcs[static_cast<std::size_t>(fill[v.i]++)] = {v.j, a, b};
    arcs[static_cast<std::size_t>(fill[v.j]++)] = {v.i, a, b};
  });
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
    for (std::int64_t a = head[i]; a < head[i + 1]; ++a) {
      const Arc& e = arcs[static_cast<std::size_t>(a)];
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
  for (int id : R.order) R.t_ig[id] = t_of(s_ig[id]);  // every arc ends by the horizon, so every ignition does

  // 3. Where the online run would stop: the step of the last ignition when every particle reacts, else
  // the first step after the last window closes.
  long last_ig = 0;
  for (int id : R.order) last_ig = std::max(last_ig, s_ig[id]);
  long e;
  if (R.ignited_count() == n) {
    e = last_ig;
  } else if (!std::isfinite(R.last_window_close_s())) {
    return out;  // alpha_min = 0: a window never closes, the run goes on to its horizon
  } else {
    const double L = R.last_window_close_s();
    e = std::max(last_ig, static_cast<long>(std::floor(L / dt)) - 1);
    while (!(t_of(e) > L)) ++e;
  }
  out.end_step = e <= horizon ? e : -1;
  return out;
}

}  // namespace millviz
