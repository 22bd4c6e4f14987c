// Waits for the end of a run: SIGINT/SIGTERM, a duration, or raise() from a source that ended.
// Construct it first in main(): it blocks the signals so every later thread inherits the mask
// and only wait() receives them (sigtimedwait), with no async signal handler.
#pragma once

#include <atomic>
#include <string>

namespace refmap::daemon {

class StopSignal {
 public:
  StopSignal();
  // Returns why the run ends: "signal SIGINT", "duration", "source ended".
  std::string wait(double max_seconds);  // max_seconds <= 0: no limit
  void raise();  // from any thread

 private:
  std::atomic<bool> raised_{false};
};

}  // namespace refmap::daemon
