// Progress over a whole command (`table1`, `figures`, `ensemble`): items (runs, figures) done of the
// total, the elapsed wall time and an ETA, on stderr. A terminal gets one line refreshed in place;
// anything else (a log file) gets one line per change, so a log stays readable. With estimated costs
// (set_costs, docs/commands.md "Progress"), the ETA is the estimate of what is left scaled by what
// the work so far took against its estimate; the current item reports the share of it that is done.
// Without them, the items left are taken to cost what the finished ones did on average.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "scene.h"

namespace millviz {

class CommandProgress {
 public:
  // `command`: the prefix of every line ("table1"); `total`: items the command has; `enabled`: false
  // prints nothing (--no-progress).
  CommandProgress(std::string command, std::size_t total, bool enabled);
  // Item `name` starts: a line "<command>: [k of N] <name> <detail>; d done in <elapsed>, ETA <eta>".
  void start(const std::string& name, const std::string& detail = "");
  // The current item finished.
  void finish();
  // A line for the current item now, when one is due (on a terminal every 0.5 s, else every 10 s): for
  // an item that reports no steps of its own (a wait for the runs beside).
  void tick();
  // Items done so far set from outside (the ensemble counts finished run folders); prints on change.
  void set_done(std::size_t done, std::size_t done_before_start);
  // Text for a run's own progress line: "[k/N name] " (empty when there is no current item).
  std::string prefix() const;
  // Estimated costs [s] of the items in the order they start (they may grow: add_item).
  void set_costs(std::vector<double> costs_s) { costs_ = std::move(costs_s); }
  // One more item of estimated cost `cost_s` (a seed tried again), inserted after the current one.
  void add_item(double cost_s);
  // The current item: the share of it done [0, 1] and its estimated cost now [s] (a run learns its end).
  void item_progress(double fraction, double cost_s);
  // Work that runs beside the items, on a lane of its own (`table1`'s second lane), counted as the last
  // item: its estimated cost [s] and a function that returns the estimate of it done so far [s] (called
  // from the thread that asks for the ETA; it reads atomics). The ETA is then the later of the two lanes'
  // ends (two_lane_eta_s).
  void set_beside(double cost_s, std::function<double()> done_s);
  // ETA of the whole command [s] when the current item needs `item_left_s` more; < 0: unknown.
  double eta_s(double item_left_s) const;
  // "d of N done, <elapsed>, ETA <eta>" for the refreshed line.
  std::string summary() const;
  bool enabled() const { return on_; }
  bool terminal() const { return tty_; }
  std::size_t total() const { return total_; }
  void end_line();  // ends a refreshed line on a terminal (call once at the end)

 private:
  double elapsed_s() const;
  double beside_eta_s() const;
  std::string command_, name_;
  std::size_t total_ = 0, done_ = 0, done0_ = 0, current_ = 0;
  std::size_t last_printed_ = std::numeric_limits<std::size_t>::max();
  double finished_at_s_ = 0;  // [s] elapsed when the last item finished
  std::vector<double> costs_;  // estimated cost of each item [s]
  double item_fraction_ = 0, item_cost_ = -1;  // of the current item (item_progress)
  double beside_cost_ = 0;                 // [s] estimate of the work beside the items (0: none)
  std::function<double()> beside_done_;    // [s] its estimate done so far
  double main_end_s_ = -1;            // [s] elapsed when the main lane's items were done (the wait started)
  double beside_at_main_end_s_ = 0;   // [s] of estimate the lane beside had done then
  bool on_ = true, tty_ = false, pending_newline_ = false;
  std::chrono::steady_clock::time_point t0_, item_t0_, last_tick_;
};

// ETA [s] of two lanes that run at the same time (docs/commands.md "Progress"): the main lane's items,
// `main_left_est_s` of estimate left after `main_done_est_s` done in `main_elapsed_s` of wall time, and
// the lane beside them, `beside_left_est_s` left after `beside_done_est_s` done. While the main lane runs,
// the lane beside goes on at the rate it has had so far (its share of the cores; 0 until it has reported
// progress, so the first ETAs count it as starting after the main lane); once the main lane is done, the
// rest of it runs at the main lane's measured pace (its estimate times the main lane's wall over
// estimate), or at its own pace since then (`after_s` of wall time, `beside_after_est_s` done in it) once
// that has lasted kOwnPaceAfterS (two of a run's 10 s progress reports in a log). Paces are clamped to
// 0.05-20 s of wall time per second of estimate. Negative estimates count as 0.
struct TwoLanes {
  double main_left_est_s = 0, main_done_est_s = 0, main_elapsed_s = 0;
  double beside_left_est_s = 0, beside_done_est_s = 0;
  double elapsed_s = 0;                              // [s] wall time of the command so far
  bool main_done = false;
  double after_s = 0, beside_after_est_s = 0;        // [s] since the main lane was done, and the estimate done since
};
double two_lane_eta_s(const TwoLanes& l);
constexpr double kOwnPaceAfterS = 20;  // [s]

// Estimated wall time [s] of a run before it runs (docs/commands.md "Progress"): the mechanics
// from `from_s` to `to_s` of simulated time at kNsPerParticleStep per particle-step and thread (0.65 of
// it in the first four swings, 1.35 times it for the literal reading), plus 0.8 s for the replay and the
// outputs. expected_end_s: where
// a run is expected to end, the outputs' last time or, with the reaction, the first ignition (relaxation
// + half a period) plus a spread of the larger of 0.15 s (0.25 s for d_ig below 0.3 mm) and 3.5 times
// the time a particle takes to reach alpha_min (Eq. 2), at most the horizon; set by eye on 0.1.0's 16-seed
// Table 1 ensemble (design reading): 0.72 to 1.24 of each run's median simulated time.
double expected_end_s(const Scene& s);
double estimated_run_cost_s(const Scene& s, double from_s, double to_s, int threads);
// A figure's drawing [s] (figure 2 renders two frames, 0.5 s; a plot 0.1 s, as measured).
double estimated_figure_cost_s(int number);
constexpr double kNsPerParticleStep = 40;  // [ns] one thread, a step of a run past its first swings (with its log)
// How much dearer a run is with its proximity log on the engine's thread than on a thread of its own
// (docs/speed.md "Proximity log": 1.92 design, 2.25 literal), for the runs a command runs beside its first.
inline double log_on_engine_thread_factor(const Scene& s) { return s.reading == "literal" ? 2.25 : 1.92; }

}  // namespace millviz
