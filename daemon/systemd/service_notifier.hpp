// The service manager's notification protocol (sd_notify(3)): READY, STATUS, WATCHDOG,
// RELOADING, STOPPING as datagrams to $NOTIFY_SOCKET. Every call is a no-op when the process
// was not started by systemd (no NOTIFY_SOCKET), so refmapd behaves the same from a terminal.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace refmap::systemd {

class ServiceNotifier {
 public:
  // Each returns true when the datagram was sent, false when notification is off or failed
  // (the daemon must not stop for a lost notification: the watchdog will tell).
  bool ready();                         // READY=1: start-up done (Type=notify)
  bool status(std::string_view text);   // STATUS=<text>, shown by `systemctl status`
  bool watchdog();                      // WATCHDOG=1: keep-alive for WatchdogSec=
  bool reloading();                     // RELOADING=1 + MONOTONIC_USEC=<now>; ready() after
  bool stopping();                      // STOPPING=1: shutdown has begun
  // Any assignment list, newline separated ("KEY=VALUE\nKEY=VALUE").
  bool notify(const std::string& state);

  // NOTIFY_SOCKET is set (non-empty).
  bool enabled() const;
  // WatchdogSec= as systemd passed it (WATCHDOG_USEC, for this PID when WATCHDOG_PID is set);
  // nullopt when the watchdog is off.
  std::optional<std::chrono::microseconds> watchdog_interval() const;
};

// "STATUS=<text>" with line breaks turned into spaces: a newline would start a new assignment,
// so a status text could otherwise forge e.g. READY=1.
std::string status_message(std::string_view text);
// "RELOADING=1\nMONOTONIC_USEC=<monotonic_usec>" (systemd 253 and later use the stamp to match
// the reload with the READY=1 that ends it; older versions ignore it).
std::string reloading_message(std::uint64_t monotonic_usec);

}  // namespace refmap::systemd
