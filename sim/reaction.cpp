#include "reaction.h"

#include <algorithm>
#include <iterator>
#include <array>
#include <sstream>

#include "io.h"
#include "rng.h"

namespace millviz {


ReactionParams ReactionParams::from(const Scene& s) {
  ReactionParams p;
  p.k_per_s = s.rate_constant_per_s;
  p.n = s.avrami_exponent;
  p.d_ig_m = s.ignition_gap_m;
  p.alpha_min = s.alpha_min;
  p.t_relax_s = s.relaxation_periods * s.period_s();
  p.check_interval_steps = s.check_interval_steps;
  return p;
}

OnlineReaction::OnlineReaction(const ReactionParams& p, int n, double r, std::uint64_t seed)
    : p_(p), n_(n), r_(r), seed_(seed) {
  tau_open_ = jmak_time(p_.k_per_s, p_.n, p_.alpha_min);         // alpha reaches alpha_min
  tau_close_ = jmak_time(p_.k_per_s, p_.n, 1.0 - p_.alpha_min);  // alpha reaches alpha_max = 1 - alpha_min
  t_ig_.assign(n_, kNever);
  igniter_.assign(n_, -1);
  gap_.assign(n_, 0.0);
  cell_of_.assign(n_, -1);
}

void OnlineReaction::after_step(const Simulation& sim, const ImpactLog* impacts) {
  if (!ignited()) {
    if (sim.time_s() >= p_.t_relax_s) ignite_first(sim, impacts);
    return;
  }
  if (n_ignited_ < n_ && sim.step_index() % p_.check_interval_steps == 0) propagate(sim);
}

void OnlineReaction::ignite(int id, double t_s) {
  first_ = IgnitionEvent{};
  first_.particle = id;
  first_.t_s = t_s;
  t_ig_[id] = t_s;
  order_.push_back(id);
  n_ignited_ = 1;
}

void OnlineReaction::ignite_first(const Simulation& sim, const ImpactLog* impacts) {
  if (!impacts) return;  // the candidates come from the impact log, observed at this step before us
  const long step = sim.step_index();
  if (pending_wall_ < 0) {
    for (int w = 0; w < 2; ++w) {  // the two bases; base- first when both start at one step
      if (impacts->open_impact(w) && !impacts->compressed_now(w).empty()) {
        pending_wall_ = w;
        pending_speed_m_s_ = impacts->open_impact(w)->normal_speed_m_s;
        break;
      }
    }
    if (pending_wall_ < 0) return;
  }
  if (impacts->open_impact(pending_wall_)) {  // the impact goes on: add the particles compressed now
    std::vector<int> merged;
    const std::vector<int>& now = impacts->compressed_now(pending_wall_);
    std::set_union(pending_ids_.begin(), pending_ids_.end(), now.begin(), now.end(), std::back_inserter(merged));
    pending_ids_.swap(merged);
    return;
  }
  // the impact ended at this step (the ball left the impact gap): draw among all it compressed
  const auto pick = random_below(pending_ids_.size(), RngStream::Ignition, seed_, static_cast<std::uint64_t>(step));
  first_.particle = pending_ids_[pick];
  first_.t_s = sim.time_s();
  first_.wall = pending_wall_;
  first_.candidates = static_cast<int>(pending_ids_.size());
  first_.impact_speed_m_s = pending_speed_m_s_;
  t_ig_[first_.particle] = first_.t_s;
  order_.push_back(first_.particle);
  n_ignited_ = 1;
}

void OnlineReaction::propagate(const Simulation& sim) {
  const double t = sim.time_s();
  // Reacting particles inside their window: alpha_min <= alpha <= 1 - alpha_min.
  std::vector<int> active;
  for (int id : order_) {
    const double tau = t - t_ig_[id];
    if (tau >= tau_open_ && tau <= tau_close_) active.push_back(id);
  }
  if (active.empty()) return;
  std::sort(active.begin(), active.end());  // lowest igniter id wins a tie
  // Grid of the not-yet-reacting particles over their bounding box: cells of at least the largest centre
  // distance in range, so every pair in range lies in neighbouring cells.
  const double reach = 2 * r_ + p_.d_ig_m;  // surface gap <= d_ig  <=>  centre distance <= 2 r + d_ig [m]
  const auto X = sim.x(), Y = sim.y(), Z = sim.z();
  px_.resize(n_);
  py_.resize(n_);
  pz_.resize(n_);
  std::array<double, 3> lo{kNever, kNever, kNever}, hi{-kNever, -kNever, -kNever};
  for (int id = 0; id < n_; ++id) {
    px_[id] = X[id];
    py_[id] = Y[id];
    pz_[id] = Z[id];
    const double p[3] = {px_[id], py_[id], pz_[id]};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  }
  grid_ = CellGrid::covering(lo, hi, reach, std::max(4096L, 8L * n_));
  for (int id = 0; id < n_; ++id) cell_of_[id] = t_ig_[id] != kNever ? -1 : grid_.cell_at(px_[id], py_[id], pz_[id]);
  grid_.sort(cell_of_);
  std::vector<std::pair<int, int>> fresh;  // (ignited, igniter) of this check
  std::vector<double> fresh_gap;
  std::vector<char> taken(n_, 0);
  for (int i : active) {
    grid_.for_each_near(grid_.cell_at(px_[i], py_[i], pz_[i]), [&](int j) {
      if (taken[j]) return;
      const double ex = px_[i] - px_[j], ey = py_[i] - py_[j], ez = pz_[i] - pz_[j];
      const double gap = std::sqrt(ex * ex + ey * ey + ez * ez) - 2 * r_;  // surface gap [m]
      if (gap <= p_.d_ig_m) {  // rule 1 (overlap counts as within range); rule 2 holds for i
        taken[j] = 1;
        fresh.emplace_back(j, i);
        fresh_gap.push_back(gap);
      }
    });
  }
  // Ignitions take effect after the check: a particle ignited now ignites others from the next check on.
  std::vector<std::size_t> idx(fresh.size());
  for (std::size_t k = 0; k < idx.size(); ++k) idx[k] = k;
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return fresh[a].first < fresh[b].first; });
  for (std::size_t k : idx) {
    const int j = fresh[k].first;
    t_ig_[j] = t;
    igniter_[j] = fresh[k].second;
    gap_[j] = fresh_gap[k];
    order_.push_back(j);
    ++n_ignited_;
  }
}

namespace {
// Beyond this time after ignition k tau^n > 40, so exp(-k tau^n) < 2^-57 and Eq. (2) rounds to exactly 1.0:
// skipping pow and exp there changes no bit.
double tau_one(const ReactionParams& p) { return std::pow(40.0 / p.k_per_s, 1.0 / p.n); }
}  // namespace

double ReactionResult::alpha_cum(double t) const {
  const double t1 = tau_one(p);
  double s = 0;  // Eq. (3): alpha_cum = (1/N_p) sum_i alpha_i(t)
  for (int id : order) {
    const double tau = t - t_ig[id];
    s += tau > t1 ? 1.0 : jmak_alpha(p.k_per_s, p.n, tau);
  }
  return n > 0 ? s / n : 0.0;
}

std::vector<double> ReactionResult::alphas(double t) const {
  const double t1 = tau_one(p);
  std::vector<double> a(n, 0.0);
  for (int id : order) {
    const double tau = t - t_ig[id];
    a[id] = tau > t1 ? 1.0 : jmak_alpha(p.k_per_s, p.n, tau);
  }
  return a;
}

double ReactionResult::last_window_close_s() const {
  const double tau_close = jmak_time(p.k_per_s, p.n, 1.0 - p.alpha_min);
  double t = -kNever;
  for (int id : order) t = std::max(t, t_ig[id] + tau_close);
  return t;
}

ReactionResult OnlineReaction::result() const {
  ReactionResult r;
  r.p = p_;
  r.n = n_;
  r.t_ig = t_ig_;
  r.igniter = igniter_;
  r.gap_m = gap_;
  r.order = order_;
  r.first = first_;
  return r;
}

}  // namespace millviz
