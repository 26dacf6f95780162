// Progress over a whole command (`table1`, `figures`, `ensemble`): items (runs) done of the total, the
// elapsed wall time and an ETA, on stderr. A terminal gets one line refreshed in place; anything else
// (a log file) gets one line per change, so a log stays readable. The ETA assumes that the items left
// cost on average what the finished ones cost (a run that simulates costs far more than one that only
// replays on a cached trajectory, so the ETA is a rough one early in a command).
#pragma once

#include <chrono>
#include <cstddef>
#include <limits>
#include <string>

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
  // Items done so far set from outside (the ensemble counts finished run folders); prints on change.
  void set_done(std::size_t done, std::size_t done_before_start);
  // Text for a run's own progress line: "[k/N name] " (empty when there is no current item).
  std::string prefix() const;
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
  std::string command_, name_;
  std::size_t total_ = 0, done_ = 0, done0_ = 0, current_ = 0;
  std::size_t last_printed_ = std::numeric_limits<std::size_t>::max();
  double finished_at_s_ = 0;  // [s] elapsed when the last item finished
  bool on_ = true, tty_ = false, pending_newline_ = false;
  std::chrono::steady_clock::time_point t0_, item_t0_;
};

}  // namespace millviz
