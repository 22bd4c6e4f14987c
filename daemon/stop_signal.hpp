// Waits for the end of a run: SIGINT/SIGTERM, a duration, or raise() from a source that ended.
// Construct it first in main(): it blocks the signals so every later thread inherits the mask
// and only wait() receives them (sigtimedwait), with no async signal handler.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

namespace refmap::daemon {

class StopSignal {
 public:
  // reload_on_hup: SIGHUP is also caught (wait_event() reports it); otherwise it keeps its
  // default action.
  explicit StopSignal(bool reload_on_hup = false);

  // Returns why the run ends: "signal SIGINT", "duration", "source ended".
  std::string wait(double max_seconds);  // max_seconds <= 0: no limit

  struct Event {
    enum class Kind : std::uint8_t { Stop, Reload, Timeout };
    Kind kind = Kind::Timeout;
    std::string reason;  // Stop: as wait() returns it
  };
  // Waits at most `seconds` (> 0) for a stop or, with reload_on_hup, a SIGHUP.
  Event wait_event(double seconds);

  void raise();  // from any thread

 private:
  bool reload_on_hup_;
  std::atomic<bool> raised_{false};
};

}  // namespace refmap::daemon
