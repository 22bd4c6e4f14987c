#include "daemon/systemd/heartbeat_watchdog.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <exception>
#include <utility>

namespace refmap::systemd {
namespace {

using std::chrono::milliseconds;
using clock = std::chrono::steady_clock;

constexpr milliseconds kMinPeriod{10};
constexpr milliseconds kMinLimit{100};
constexpr milliseconds kMaxAny{3'600'000};

std::string out_of_range(const char* field, milliseconds value, const char* allowed) {
  return std::string(field) + " = " + std::to_string(value.count()) + " ms: must be " + allowed;
}

double seconds(std::chrono::nanoseconds d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

std::string WatchdogOptions::validate() const {
  if (period != milliseconds::zero() && (period < kMinPeriod || period > kMaxAny))
    return out_of_range("period", period, "0 (WatchdogSec / 2) or in [10, 3600000] ms");
  if (stall_limit < kMinLimit || stall_limit > kMaxAny)
    return out_of_range("stall_limit", stall_limit, "in [100, 3600000] ms");
  if (status_period < kMinLimit || status_period > kMaxAny)
    return out_of_range("status_period", status_period, "in [100, 3600000] ms");
  return {};
}

HeartbeatWatchdog::HeartbeatWatchdog(ServiceNotifier& notifier, WatchdogOptions options,
                                     StallProbe stalled_for, StatusText status_text)
    : notifier_(notifier),
      options_(options),
      stalled_for_(std::move(stalled_for)),
      status_text_(std::move(status_text)) {}

HeartbeatWatchdog::~HeartbeatWatchdog() { stop(); }

bool HeartbeatWatchdog::start() {
  if (thread_.joinable()) return true;
  if (!notifier_.enabled()) return false;
  const auto interval = notifier_.watchdog_interval();
  if (options_.period > milliseconds::zero()) {
    ping_period_ = options_.period;
    if (interval && ping_period_ >= *interval) {
      // A ping period at or past WatchdogSec would get a healthy service killed.
      spdlog::warn("refmapd: watchdog period {} ms is not below WatchdogSec ({} ms); using {} ms",
                   options_.period.count(),
                   std::chrono::duration_cast<milliseconds>(*interval).count(),
                   std::chrono::duration_cast<milliseconds>(*interval / 2).count());
      ping_period_ = *interval / 2;
    }
  } else if (interval) {
    ping_period_ = *interval / 2;
  }
  if (ping_period_ == std::chrono::nanoseconds::zero() && !status_text_) return false;
  {
    const std::lock_guard lock(mutex_);
    stop_requested_ = false;
  }
  thread_ = std::thread([this] { run(); });
  return true;
}

void HeartbeatWatchdog::stop() {
  {
    const std::lock_guard lock(mutex_);
    stop_requested_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool HeartbeatWatchdog::check_health() {
  std::chrono::nanoseconds busy{0};
  std::string probe_error;
  try {
    busy = stalled_for_ ? stalled_for_() : std::chrono::nanoseconds::zero();
  } catch (const std::exception& e) {
    probe_error = e.what();  // a heartbeat that cannot be read is no proof of life
  }
  const bool healthy = probe_error.empty() && busy < options_.stall_limit;
  const bool was_stalled = stalled_.load(std::memory_order_relaxed);
  if (!healthy && !was_stalled) {
    stalls_.fetch_add(1, std::memory_order_relaxed);
    if (!probe_error.empty()) {
      spdlog::error("refmapd: watchdog: the pipeline's heartbeat cannot be read ({}); watchdog "
                    "pings stop", probe_error);
    } else {
      spdlog::error(
          "refmapd: pipeline stalled: a stage has been on one scan for {:.1f} s (limit {:.1f} s); "
          "watchdog pings stop, systemd restarts the service when WatchdogSec runs out",
          seconds(busy), seconds(options_.stall_limit));
    }
  } else if (healthy && was_stalled) {
    spdlog::warn("refmapd: pipeline recovered after a stall of at least {:.1f} s; watchdog pings "
                 "resume", seconds(last_stall_));
  }
  last_stall_ = healthy ? std::chrono::nanoseconds::zero() : std::max(last_stall_, busy);
  stalled_.store(!healthy, std::memory_order_relaxed);
  return healthy;
}

void HeartbeatWatchdog::send_status() {
  std::string text;
  try {
    text = status_text_();
  } catch (const std::exception& e) {
    spdlog::error("refmapd: watchdog: status text failed: {}", e.what());
    return;
  }
  if (stalled()) {
    text = fmt::format("stalled {:.1f} s (limit {:.1f} s); {}", seconds(last_stall_),
                       seconds(options_.stall_limit), text);
  }
  if (notifier_.status(text)) status_updates_.fetch_add(1, std::memory_order_relaxed);
}

void HeartbeatWatchdog::run() {
  const bool pinging = ping_period_ > std::chrono::nanoseconds::zero();
  const bool reporting = static_cast<bool>(status_text_);
  auto next_ping = clock::now();
  auto next_status = next_ping;
  std::unique_lock lock(mutex_);
  while (!stop_requested_) {
    lock.unlock();
    const auto now = clock::now();
    if (pinging && now >= next_ping) {
      if (check_health() && notifier_.watchdog()) pings_.fetch_add(1, std::memory_order_relaxed);
      next_ping = now + ping_period_;
    }
    if (reporting && now >= next_status) {
      if (!pinging) check_health();  // the STATUS= text still tells of a stall
      send_status();
      next_status = now + options_.status_period;
    }
    auto wake_at = clock::time_point::max();
    if (pinging) wake_at = std::min(wake_at, next_ping);
    if (reporting) wake_at = std::min(wake_at, next_status);
    lock.lock();
    wake_.wait_until(lock, wake_at, [this] { return stop_requested_; });
  }
}

}  // namespace refmap::systemd
