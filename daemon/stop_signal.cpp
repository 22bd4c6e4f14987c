#include "daemon/stop_signal.hpp"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>

namespace refmap::daemon {
namespace {

sigset_t stop_signals(bool with_hup) {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR1);  // raise(): wakes wait() from another thread
  if (with_hup) sigaddset(&set, SIGHUP);
  return set;
}

timespec to_timespec(std::chrono::nanoseconds d) {
  timespec t{};
  t.tv_sec = static_cast<time_t>(d.count() / 1000000000);
  t.tv_nsec = static_cast<long>(d.count() % 1000000000);
  return t;
}

}  // namespace

StopSignal::StopSignal(bool reload_on_hup) : reload_on_hup_(reload_on_hup) {
  const sigset_t set = stop_signals(reload_on_hup_);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

void StopSignal::raise() {
  raised_.store(true);
  ::kill(::getpid(), SIGUSR1);
}

StopSignal::Event StopSignal::wait_event(double seconds) {
  if (raised_.load()) return {Event::Kind::Stop, "source ended"};
  const sigset_t set = stop_signals(reload_on_hup_);
  const timespec timeout = to_timespec(std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(std::max(seconds, 1e-6))));
  const int sig = sigtimedwait(&set, nullptr, &timeout);
  if (sig == SIGINT) return {Event::Kind::Stop, "signal SIGINT"};
  if (sig == SIGTERM) return {Event::Kind::Stop, "signal SIGTERM"};
  if (sig == SIGHUP) return {Event::Kind::Reload, "signal SIGHUP"};
  if (raised_.load()) return {Event::Kind::Stop, "source ended"};
  return {};
}

std::string StopSignal::wait(double max_seconds) {
  const sigset_t set = stop_signals(false);
  using Clock = std::chrono::steady_clock;
  const Clock::time_point deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(max_seconds));
  for (;;) {
    if (raised_.load()) return "source ended";
    std::chrono::nanoseconds wait_for = std::chrono::seconds(1);
    if (max_seconds > 0) {
      const auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - Clock::now());
      if (left <= std::chrono::nanoseconds(0)) return "duration";
      wait_for = std::min(wait_for, left);
    }
    const timespec timeout = to_timespec(wait_for);
    const int sig = sigtimedwait(&set, nullptr, &timeout);
    if (sig == SIGINT) return "signal SIGINT";
    if (sig == SIGTERM) return "signal SIGTERM";
  }
}

}  // namespace refmap::daemon
