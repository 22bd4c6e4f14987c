// The progress line on a terminal (issue 17): ProgressMeter's text redrawn in place (carriage
// return, erase to the end of the line) at most twice a second, closed with a newline by
// finish(). When the file descriptor is not a terminal (a log, CI, a pipe) it writes nothing.
#pragma once

#include <unistd.h>

#include <chrono>
#include <string>

#include "daemon/progress/progress_meter.hpp"

namespace refmap::daemon::progress {

class TerminalProgress {
 public:
  TerminalProgress(std::string label, ProgressUnit unit, double total, int fd = STDERR_FILENO);
  ~TerminalProgress();  // finish() with the last state, if not called
  TerminalProgress(const TerminalProgress&) = delete;
  TerminalProgress& operator=(const TerminalProgress&) = delete;

  bool active() const { return active_; }  // the descriptor is a terminal
  void update(const ProgressState& state);
  // The closing line and a newline; later calls do nothing.
  void finish(const ProgressState& state);

 private:
  double now_s() const;
  void draw(const std::string& text, bool end_line);

  int fd_;
  bool active_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point origin_;
  ProgressMeter meter_;
  ProgressState last_;
};

}  // namespace refmap::daemon::progress
