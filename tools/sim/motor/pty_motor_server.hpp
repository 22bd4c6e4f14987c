// Serves an emulated Dynamixel XM430 on a pseudo-terminal, as a USB adapter would: the slave
// side's path is published by a symlink (a stable path like /dev/serial/by-id/...), a thread
// answers Protocol 2.0 packets and advances the physics, and faults can be injected:
// dropped replies, replies with a bad CRC, a blocked shaft (stall), and unplug / re-plug
// (the master is closed and the symlink removed; after a delay a new pty appears at the same
// symlink). docs/motor.md, "Emulator".
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "tools/sim/motor/xm430_emulator.hpp"

namespace refmap::sim::motor {

// Faults on a schedule (all off by default; deterministic: counted replies and host time).
struct MotorFaults {
  unsigned drop_every = 0;      // drop every N-th reply (0: never)
  unsigned bad_crc_every = 0;   // corrupt the CRC of every N-th reply (0: never)
  double stall_after_s = 0.0;   // block the shaft this long after start ...
  double stall_seconds = 0.0;   // ... for this long (0: never)
  double unplug_after_s = 0.0;  // unplug this long after start (0: never) ...
  double replug_seconds = 1.0;  // ... and re-plug after this long
};

struct PtyMotorServerOptions {
  std::string link_path;  // symlink to the current pty slave (required)
  Xm430Config servo{};
  MotorFaults faults{};
  std::function<void(std::string_view)> log;  // events; may be empty
};

struct PtyMotorCounters {
  std::atomic<std::uint64_t> packets{0}, replies{0}, dropped{0}, corrupted{0}, unplugs{0}, ptys{0},
      garbage_bytes{0};
};

class PtyMotorServer {
 public:
  // Creates the first pty and the symlink and starts serving. Throws std::runtime_error.
  explicit PtyMotorServer(PtyMotorServerOptions options);
  ~PtyMotorServer();  // stops, closes the pty, removes the symlink
  PtyMotorServer(const PtyMotorServer&) = delete;
  PtyMotorServer& operator=(const PtyMotorServer&) = delete;

  void stop();
  const std::string& link_path() const;

  // The emulated rig angle (rad), updated every couple of milliseconds; lock-free, for the
  // scanner simulation.
  double angle_rad() const;
  // A consistent copy of the servo's state (takes the emulator's lock).
  Xm430State state() const;
  const PtyMotorCounters& counters() const;

  // Injections, thread-safe.
  void drop_replies(unsigned n);
  void corrupt_replies(unsigned n);
  void set_blocked(bool blocked);
  void set_temperature(std::uint8_t celsius);
  void set_hardware_error(std::uint8_t bits);
  void expire_watchdog();  // as if the client had been silent for the watchdog's period
  void unplug(std::chrono::milliseconds replug_after);
  bool plugged() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace refmap::sim::motor
