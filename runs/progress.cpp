#include "progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "io.h"
#include "jmak.h"

namespace millviz {

CommandProgress::CommandProgress(std::string command, std::size_t total, bool enabled)
    : command_(std::move(command)), total_(total), on_(enabled), tty_(isatty(STDERR_FILENO) != 0),
      t0_(std::chrono::steady_clock::now()), item_t0_(t0_) {}

double CommandProgress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

void CommandProgress::add_item(double cost_s) {
  ++total_;
  if (costs_.empty()) return;
  const std::size_t at = std::min(costs_.size(), current_ > 0 ? current_ : done_);  // after the current item
  costs_.insert(costs_.begin() + static_cast<std::ptrdiff_t>(at), cost_s);
}

void CommandProgress::item_progress(double fraction, double cost_s) {
  item_fraction_ = std::clamp(fraction, 0.0, 1.0);
  item_cost_ = cost_s;
}

void CommandProgress::set_beside(double cost_s, std::function<double()> done_s) {
  beside_cost_ = cost_s;
  beside_done_ = std::move(done_s);
}

namespace {
// Wall time per second of estimate [s/s] of work measured so far, clamped to 0.05-20; 1 before any.
double measured_pace(double wall_s, double est_s) { return est_s > 0 && wall_s > 0 ? std::clamp(wall_s / est_s, 0.05, 20.0) : 1.0; }
}  // namespace

double two_lane_eta_s(const TwoLanes& l) {
  const double main_left = std::max(0.0, l.main_left_est_s), main_done = std::max(0.0, l.main_done_est_s);
  const double beside_left = std::max(0.0, l.beside_left_est_s), beside_done = std::max(0.0, l.beside_done_est_s);
  const double pace = measured_pace(l.main_elapsed_s, main_done);  // the main lane's
  if (l.main_done) {
    if (l.after_s >= kOwnPaceAfterS && l.beside_after_est_s > 0) return beside_left * measured_pace(l.after_s, l.beside_after_est_s);
    return beside_left * pace;
  }
  const double main_wall = main_left * pace;  // [s] until the main lane is done
  const double beside_rate = l.elapsed_s > 0 ? beside_done / l.elapsed_s : 0.0;  // [s of estimate / s] beside it
  const double beside_rest = std::max(0.0, beside_left - beside_rate * main_wall);  // left when the main lane is done
  return main_wall + beside_rest * pace;
}

double CommandProgress::beside_eta_s() const {
  // The items before the last are the main lane; the last is the wait for the lane beside.
  const std::size_t main_items = total_ - 1;
  const std::size_t cur = current_ > 0 ? current_ - 1 : done_;  // index of the current (or next) item
  const bool in_main = current_ > 0 && cur < main_items;
  TwoLanes l;
  l.elapsed_s = elapsed_s();
  l.main_done = cur >= main_items;
  for (std::size_t k = 0; k < main_items; ++k) {
    const double c = (in_main && k == cur && item_cost_ >= 0) ? item_cost_ : costs_[k];  // the current run's own estimate
    const double done = in_main && k == cur ? item_fraction_ * c : (k < cur ? c : 0.0);
    l.main_done_est_s += done;
    l.main_left_est_s += c - done;
  }
  const double main_end = main_end_s_ >= 0 ? main_end_s_ : l.elapsed_s;  // (between its last item and the wait: now)
  l.main_elapsed_s = l.main_done ? main_end : l.elapsed_s;
  const double b = beside_done_ ? beside_done_() : 0.0;
  l.beside_done_est_s = b;
  l.beside_left_est_s = beside_cost_ - b;
  if (l.main_done && main_end_s_ >= 0) l.after_s = l.elapsed_s - main_end_s_, l.beside_after_est_s = b - beside_at_main_end_s_;
  return two_lane_eta_s(l);
}

double CommandProgress::eta_s(double item_left_s) const {
  const std::size_t left = total_ > done_ ? total_ - done_ : 0;
  if (left == 0) return 0;
  if (beside_cost_ > 0 && costs_.size() == total_) return beside_eta_s();
  if (costs_.size() == total_) {  // estimated costs: what is left, scaled by measured over estimated so far
    const std::size_t cur = current_ > 0 ? current_ - 1 : done_;  // index of the current (or next) item
    const double cur_cost = current_ > 0 && item_cost_ >= 0 ? item_cost_ : costs_[cur];
    const double cur_done = current_ > 0 ? item_fraction_ * cur_cost : 0;
    double est_done = cur_done, est_left = -cur_done;
    for (std::size_t k = done0_; k < cur; ++k) est_done += costs_[k];
    for (std::size_t k = cur; k < total_; ++k) est_left += k == cur ? cur_cost : costs_[k];
    return std::max(0.0, est_left * measured_pace(elapsed_s(), est_done));
  }
  const std::size_t finished = done_ - done0_;  // done by this command (not found done at its start)
  if (finished == 0) return -1;
  const double per_item = finished_at_s_ / static_cast<double>(finished);  // mean of the finished items
  if (current_ > 0 && item_left_s >= 0) return item_left_s + per_item * static_cast<double>(left - 1);
  // the current item counts as having used its time so far
  const double used = current_ > 0 ? elapsed_s() - finished_at_s_ : 0.0;
  return std::max(0.0, per_item * static_cast<double>(left) - used);
}

std::string CommandProgress::summary() const {
  const double eta = eta_s(-1);
  return std::to_string(done_) + " of " + std::to_string(total_) + " done, " + fmt_duration(elapsed_s()) +
         (done_ < total_ ? ", ETA " + (eta >= 0 ? fmt_duration(eta) : std::string("-")) : std::string());
}

std::string CommandProgress::prefix() const {
  if (current_ == 0) return "";
  return "[" + std::to_string(current_) + "/" + std::to_string(total_) + " " + name_ + "] ";
}

void CommandProgress::start(const std::string& name, const std::string& detail) {
  name_ = name;
  current_ = done_ + 1;
  if (beside_cost_ > 0 && current_ == total_ && main_end_s_ < 0) {  // the wait for the lane beside: the main lane is done
    main_end_s_ = elapsed_s();
    beside_at_main_end_s_ = beside_done_ ? beside_done_() : 0.0;
  }
  item_fraction_ = 0, item_cost_ = -1;
  item_t0_ = last_tick_ = std::chrono::steady_clock::now();  // the start's own line; a tick after the interval
  if (!on_) return;
  if (pending_newline_) std::fprintf(stderr, "\n"), pending_newline_ = false;
  std::fprintf(stderr, "%s: [%zu of %zu] %s%s%s; %s\n", command_.c_str(), current_, total_, name.c_str(),
               detail.empty() ? "" : " ", detail.c_str(), summary().c_str());
  std::fflush(stderr);
}

void CommandProgress::tick() {
  if (!on_) return;
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_tick_).count() < (tty_ ? 0.5 : 10.0)) return;
  last_tick_ = now;
  std::fprintf(stderr, tty_ ? "\r%s: [%zu of %zu] %s; %s   " : "%s: [%zu of %zu] %s; %s\n", command_.c_str(), current_, total_,
               name_.c_str(), summary().c_str());
  pending_newline_ = tty_;
  std::fflush(stderr);
}

void CommandProgress::finish() {
  if (done_ < total_) ++done_;
  finished_at_s_ = elapsed_s();
  current_ = 0;
}

void CommandProgress::set_done(std::size_t done, std::size_t done_before_start) {
  if (done != done_) finished_at_s_ = elapsed_s();
  done_ = done, done0_ = done_before_start;
  if (!on_) return;
  if (tty_) {  // refreshed in place at every call: the elapsed time moves
    std::fprintf(stderr, "\r%s: %s   ", command_.c_str(), summary().c_str());
    pending_newline_ = true;
  } else if (done != last_printed_) {  // a log: one line per change
    std::fprintf(stderr, "%s: %s\n", command_.c_str(), summary().c_str());
    last_printed_ = done;
  }
  std::fflush(stderr);
}

void CommandProgress::end_line() {
  if (on_ && tty_ && pending_newline_) std::fprintf(stderr, "\n");
  pending_newline_ = false;
}

double expected_end_s(const Scene& s) {
  double last_output = 0;
  for (const auto* v : {&s.snapshot_times_s, &s.histogram_times_s})
    for (double t : *v) last_output = std::max(last_output, t);
  if (!s.reaction_enabled) return std::max(last_output, s.t_end_s);
  const double T = s.period_s();
  const double t_first = (s.relaxation_periods + 0.5) * T;
  // Eq. (2): the time an ignited particle takes to reach alpha_min (its window opens)
  const double t_window = jmak_time(s.rate_constant_per_s, s.avrami_exponent, s.alpha_min);
  const double spread = std::max(s.ignition_gap_m < 3e-4 ? 0.25 : 0.15, 3.5 * t_window);
  return std::min(s.max_time_s, std::max(last_output, t_first + spread));
}

double estimated_run_cost_s(const Scene& s, double from_s, double to_s, int threads) {
  // the first four swings cost 0.65 of a later step (the powder still a block, few contacts), as the
  // figures' runs measured (run 16's 0.31 s at 11.6 Hz, run 13's 2 s at 14.6 Hz, design reading)
  const double early_end = 4 * s.period_s(), a = std::max(0.0, from_s), b = std::max(a, to_s);
  const double early = std::max(0.0, std::min(b, early_end) - std::min(a, early_end)), late = (b - a) - early;
  const double reading = s.reading == "literal" ? 1.35 : 1.0;  // the literal reading's walls (docs/speed.md)
  const double steps = (0.65 * early + late) / s.dt_s;
  return steps * s.particle_count * kNsPerParticleStep * 1e-9 * reading / std::max(1, threads) + 0.8;  // + replay, outputs
}

double estimated_figure_cost_s(int number) { return number == 2 ? 0.5 : 0.1; }

}  // namespace millviz
