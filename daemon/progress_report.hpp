// How refmapd shows its long work (issue 17): the progress line of a replay on a terminal, and
// the log lines of a long final Post-Filter run.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "daemon/progress/terminal_progress.hpp"
#include "daemon/scan_source.hpp"
#include "pipeline/run_progress.hpp"

namespace refmap::daemon {

// The replay's progress line on stderr when it is a terminal: bytes of the capture read of its
// size (a looping replay: scans, no total), scans per second, time left. The service's loop
// calls update() on each tick and finish() when the source ends or the run stops.
class ReplayProgress {
 public:
  ReplayProgress(const ReplayScanSource& replay, bool loop);
  void update() { line_.update(state()); }
  void finish() { line_.finish(state()); }

 private:
  progress::ProgressState state() const;
  const ReplayScanSource& replay_;
  bool loop_;
  progress::TerminalProgress line_;
};

// The text of the log lines about a final run. Pure: readings and clock values in.
class FinalRunLog {
 public:
  // `what`: e.g. "final 3D Post-Filter"; `start_s`: the clock when the run began.
  FinalRunLog(std::string what, double start_s, double interval_s = 5.0);
  // A line at most every interval while the run goes on (the first one interval after start).
  std::optional<std::string> poll(const pipeline::RunProgress::Reading& reading, double now_s);
  // The closing line with the run's duration.
  std::string done_line(double now_s) const;

 private:
  std::string what_;
  double start_s_, interval_s_, last_s_;
};

// Logs (spdlog, info) a final run's progress from its RunProgress while it lasts: what it is
// doing and how far, at most every `interval_s`, then its duration when the watch ends. A thread
// of its own reads the atomics; the run's thread never waits for it.
class FinalRunWatch {
 public:
  FinalRunWatch(std::string what, const pipeline::RunProgress& progress, double interval_s = 5.0);
  ~FinalRunWatch();  // logs the duration line
  FinalRunWatch(const FinalRunWatch&) = delete;
  FinalRunWatch& operator=(const FinalRunWatch&) = delete;

 private:
  double now_s() const;
  const pipeline::RunProgress& progress_;
  const std::chrono::steady_clock::time_point origin_;
  FinalRunLog log_;
  std::mutex mutex_;  // only for the watch thread's sleep; the run never takes it
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace refmap::daemon
