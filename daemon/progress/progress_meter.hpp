// The text of a progress line (issue 17): done / total, percent, rate in scans per second and
// the time left, from a clock value the caller passes in. Pure: no clock, no I/O (the terminal
// part is TerminalProgress). The total is in bytes (a capture: its file size) or in scans (a log
// read whole); 0 means unknown (a looping replay): the line then shows the count and the rate.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace refmap::daemon::progress {

enum class ProgressUnit : std::uint8_t { Bytes, Scans };

struct ProgressState {
  double done = 0.0;        // in the unit of the total
  std::uint64_t scans = 0;  // scans so far (the rate's count)
};

class ProgressMeter {
 public:
  // `start_s`: the clock when the work began; `min_interval_s`: the least time between two lines
  // update() returns (a terminal redrawn more often flickers and costs a write per scan).
  ProgressMeter(std::string label, ProgressUnit unit, double total, double start_s,
                double min_interval_s = 0.5);

  // The line to show at `now_s`, or nothing while the last one returned is younger than the
  // interval (the first comes one interval after the start).
  std::optional<std::string> update(const ProgressState& state, double now_s);
  // The closing line: the count reached, the mean rate and the time taken.
  std::string final_line(const ProgressState& state, double now_s) const;
  // The line at `now_s` regardless of the interval.
  std::string line(const ProgressState& state, double now_s) const;

 private:
  std::string amount(double done) const;  // "3.2/16.0 MB 20%", "1234/5000 scans 24%", "1234 scans"

  std::string label_;
  ProgressUnit unit_;
  double total_;
  double start_s_;
  double min_interval_s_;
  double last_shown_s_;
};

// "0:07", "12:05", "1:02:03".
std::string format_duration(double seconds);

}  // namespace refmap::daemon::progress
