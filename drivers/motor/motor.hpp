// The rotating rig's motor, behind a small interface so another controller can be added.
//
// A motor runs its own thread once started: it connects, starts the rotation and publishes
// time-stamped readings into a lock-free single-producer single-consumer ring. One consumer
// (the sweep assembler) pops them; health() may be read from any thread.
#pragma once

#include <cstdint>
#include <string_view>

namespace refmap::motor {

// One polled state of the rig. Host stamps: steady clock, ns since its epoch (the same clock
// as the scanner client's host times).
struct MotorReading {
  std::int64_t host_send_ns = 0;     // just before the request was written
  std::int64_t host_receive_ns = 0;  // when the complete reply had been read
  double angle_rad = 0.0;            // unwrapped rig angle (continuous across reconnects)
  double velocity_rad_s = 0.0;       // present velocity as reported by the motor
  double current_ma = 0.0;
  std::int32_t position_ticks = 0;  // raw present position
  std::uint16_t motor_tick_ms = 0;  // the motor's realtime tick (wraps at 32767)
  std::uint64_t motor_time_ms = 0;  // the tick unwrapped within one session
  std::uint32_t session = 0;        // increments with each (re)started rotation
  std::uint64_t sequence = 0;       // increments with each reading published
};

enum class MotorState : std::uint8_t {
  Stopped,          // not started, or stopped (torque off)
  Connecting,       // opening the port / waiting for the device
  Starting,         // start sequence running
  Running,          // rotating, readings flowing
  Stalled,          // goal set but the angle has not advanced for stall_timeout
  OverTemperature,  // temperature at or above the limit: torque off until it cools
  HardwareError,    // the motor latched a hardware error (alert bit): torque off
};
std::string_view to_string(MotorState state);

// A snapshot of the motor's health and counters.
struct MotorHealth {
  MotorState state = MotorState::Stopped;
  std::uint64_t readings = 0;           // published
  std::uint64_t ring_overflows = 0;     // readings dropped because the consumer fell behind
  std::uint64_t timeouts = 0;           // requests without a reply in time
  std::uint64_t retries = 0;            // requests sent again after a timeout
  std::uint64_t bad_crc = 0;            // frames with a wrong CRC
  std::uint64_t malformed = 0;          // malformed frames or replies of the wrong shape
  std::uint64_t status_errors = 0;      // replies whose ERR code was not 0
  std::uint64_t alerts = 0;             // replies with the alert bit set
  std::uint64_t stalls = 0;             // stall episodes
  std::uint64_t over_temperature = 0;   // over-temperature episodes
  std::uint64_t watchdog_expiries = 0;  // the servo's bus watchdog had fired (host silent too long)
  std::uint64_t sessions = 0;           // start sequences completed
  std::uint64_t reconnects = 0;         // links lost and reopened
  std::uint64_t open_failures = 0;
  std::uint64_t start_failures = 0;  // start sequences that failed (the link is reopened)
  std::uint8_t hardware_error = 0;   // last address 70 value read
  int temperature_c = -1;            // last temperature read (-1: not yet)
  std::uint16_t model_number = 0;
  double angle_rad = 0.0;            // latest reading's angle
  std::int64_t last_reading_ns = 0;  // latest reading's host receive stamp
};

class RotatingRigMotor {
 public:
  virtual ~RotatingRigMotor() = default;
  // Starts (or re-targets) the rotation at `rpm`; returns at once, the connection is made in
  // the background.
  virtual void start(double rpm) = 0;
  // Goal velocity 0 and torque off, then the background thread ends. Blocks until done.
  virtual void stop() = 0;
  // Consumer side of the readings ring (single consumer).
  virtual bool pop_reading(MotorReading& out) = 0;
  virtual MotorHealth health() const = 0;
};

}  // namespace refmap::motor
