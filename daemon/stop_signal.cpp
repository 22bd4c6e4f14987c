#include "daemon/stop_signal.hpp"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>

namespace refmap::daemon {
namespace {

sigset_t stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR1);  // raise(): wakes wait() from another thread
  return set;
}

}  // namespace

StopSignal::StopSignal() {
  const sigset_t set = stop_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

void StopSignal::raise() {
  raised_.store(true);
  ::kill(::getpid(), SIGUSR1);
}

std::string StopSignal::wait(double max_seconds) {
  const sigset_t set = stop_signals();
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
    timespec timeout{};
    timeout.tv_sec = static_cast<time_t>(wait_for.count() / 1000000000);
    timeout.tv_nsec = static_cast<long>(wait_for.count() % 1000000000);
    const int sig = sigtimedwait(&set, nullptr, &timeout);
    if (sig == SIGINT) return "signal SIGINT";
    if (sig == SIGTERM) return "signal SIGTERM";
  }
}

}  // namespace refmap::daemon
