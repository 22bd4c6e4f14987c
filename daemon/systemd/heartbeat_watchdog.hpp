// The service watchdog, driven by the pipeline's heartbeat. A thread of its own asks a health
// probe (Pipeline2d::stalled_for(): how long the busiest stage has been on its current scan)
// every period and sends WATCHDOG=1 only while that is below the stall limit. A timer that
// pinged unconditionally would outlive a hung pipeline; this one goes quiet when a stage
// wedges, so systemd (WatchdogSec=) kills and restarts the service. It also refreshes
// STATUS= from a text callback. Not on the per-scan path: it only reads the pipeline's atomics.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include "daemon/systemd/service_notifier.hpp"

namespace refmap::systemd {

struct WatchdogOptions {
  // Between two health checks (and pings). 0: half of systemd's WatchdogSec (WATCHDOG_USEC),
  // as sd_watchdog_enabled(3) advises; a configured period must be shorter than WatchdogSec.
  // Range 0 or [10 ms, 1 h].
  std::chrono::milliseconds period{0};
  // A stage busy on one scan for this long counts as wedged: pings stop. A scan takes
  // milliseconds; [100 ms, 1 h], default 5 s.
  std::chrono::milliseconds stall_limit{5000};
  // Between two STATUS= updates; [100 ms, 1 h], default 2 s.
  std::chrono::milliseconds status_period{2000};

  // Empty when valid, else one line naming the field, the value and the allowed range.
  std::string validate() const;
};

class HeartbeatWatchdog {
 public:
  using StallProbe = std::function<std::chrono::nanoseconds()>;
  using StatusText = std::function<std::string()>;

  // `status_text` may be empty (no STATUS= updates). The notifier is used from the watchdog
  // thread only once start() has been called.
  HeartbeatWatchdog(ServiceNotifier& notifier, WatchdogOptions options, StallProbe stalled_for,
                    StatusText status_text = {});
  ~HeartbeatWatchdog();  // stop()
  HeartbeatWatchdog(const HeartbeatWatchdog&) = delete;
  HeartbeatWatchdog& operator=(const HeartbeatWatchdog&) = delete;

  // Starts the thread unless the notifier is off (not under systemd). The ping period is
  // options.period, else WatchdogSec / 2; with neither, only STATUS= is sent. Returns whether
  // the thread runs. Call once.
  bool start();
  // Wakes the thread and joins it; idempotent.
  void stop();

  // The ping period in use (zero when there is none: no watchdog, no configured period).
  std::chrono::nanoseconds ping_period() const { return ping_period_; }
  // Any thread.
  std::uint64_t pings() const { return pings_.load(std::memory_order_relaxed); }
  std::uint64_t status_updates() const { return status_updates_.load(std::memory_order_relaxed); }
  bool stalled() const { return stalled_.load(std::memory_order_relaxed); }
  std::uint64_t stalls() const { return stalls_.load(std::memory_order_relaxed); }

 private:
  void run();
  bool check_health();
  void send_status();

  ServiceNotifier& notifier_;
  WatchdogOptions options_;
  StallProbe stalled_for_;
  StatusText status_text_;
  std::chrono::nanoseconds ping_period_{0};
  std::chrono::nanoseconds last_stall_{0};

  std::mutex mutex_;  // guards stop_requested_ for the condition variable only
  std::condition_variable wake_;
  bool stop_requested_ = false;
  std::thread thread_;

  std::atomic<std::uint64_t> pings_{0}, status_updates_{0}, stalls_{0};
  std::atomic<bool> stalled_{false};
};

}  // namespace refmap::systemd
