#include "progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <limits>

#include "io.h"

namespace millviz {

CommandProgress::CommandProgress(std::string command, std::size_t total, bool enabled)
    : command_(std::move(command)), total_(total), on_(enabled), tty_(isatty(STDERR_FILENO) != 0),
      t0_(std::chrono::steady_clock::now()), item_t0_(t0_) {}

double CommandProgress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

double CommandProgress::eta_s(double item_left_s) const {
  const std::size_t finished = done_ - done0_;  // done by this command (not found done at its start)
  const std::size_t left = total_ > done_ ? total_ - done_ : 0;
  if (left == 0) return 0;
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
  item_t0_ = std::chrono::steady_clock::now();
  if (!on_) return;
  if (pending_newline_) std::fprintf(stderr, "\n"), pending_newline_ = false;
  std::fprintf(stderr, "%s: [%zu of %zu] %s%s%s; %s\n", command_.c_str(), current_, total_, name.c_str(),
               detail.empty() ? "" : " ", detail.c_str(), summary().c_str());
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

}  // namespace millviz
