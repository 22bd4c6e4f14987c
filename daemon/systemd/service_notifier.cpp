#include "daemon/systemd/service_notifier.hpp"

#include <systemd/sd-daemon.h>

#include <cstdint>
#include <cstdlib>
#include <ctime>

namespace refmap::systemd {

std::string status_message(std::string_view text) {
  std::string message = "STATUS=";
  message.reserve(message.size() + text.size());
  for (const char c : text) message += (c == '\n' || c == '\r') ? ' ' : c;
  return message;
}

std::string reloading_message(std::uint64_t monotonic_usec) {
  return "RELOADING=1\nMONOTONIC_USEC=" + std::to_string(monotonic_usec);
}

bool ServiceNotifier::notify(const std::string& state) {
  if (!enabled()) return false;
  return sd_notify(0, state.c_str()) > 0;
}

bool ServiceNotifier::ready() { return notify("READY=1"); }
bool ServiceNotifier::status(std::string_view text) { return notify(status_message(text)); }
bool ServiceNotifier::watchdog() { return notify("WATCHDOG=1"); }
bool ServiceNotifier::stopping() { return notify("STOPPING=1"); }

bool ServiceNotifier::reloading() {
  // CLOCK_MONOTONIC, as systemd compares it with its own (std::chrono::steady_clock does not
  // promise to be that clock).
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  const auto usec = static_cast<std::uint64_t>(now.tv_sec) * 1'000'000u +
                    static_cast<std::uint64_t>(now.tv_nsec) / 1'000u;
  return notify(reloading_message(usec));
}

bool ServiceNotifier::enabled() const {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  return socket != nullptr && *socket != '\0';
}

std::optional<std::chrono::microseconds> ServiceNotifier::watchdog_interval() const {
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) <= 0 || usec == 0) return std::nullopt;
  return std::chrono::microseconds(static_cast<std::chrono::microseconds::rep>(usec));
}

}  // namespace refmap::systemd
