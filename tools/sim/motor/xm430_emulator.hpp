// A Dynamixel XM430 servo as a pure state machine: its control table, Protocol 2.0 instruction
// handling and velocity-mode physics. No I/O and no clock of its own: the caller passes the
// time (seconds on any monotonic clock) with every call. PtyMotorServer puts it on a pty.
//
// Ground truth is the shaft angle, continuous; Present Position counts it from the last
// reboot (a reboot restarts the count within one turn, as on the real servo).
//
// Physics: in velocity mode with torque on, the position advances at the goal velocity
// (0.229 rpm per unit, no acceleration profile). It stops when torque is off, when blocked
// (set_blocked), and when the bus watchdog expires (no instruction packet for its period): the
// watchdog then reads -1 and goal-velocity writes fail with a data range error until it is
// written 0, as on the real servo.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "drivers/motor/packet.hpp"

namespace refmap::sim::motor {

struct Xm430Config {
  std::uint8_t id = 1;
  std::uint16_t model_number = 1020;  // XM430-W350
  std::uint8_t firmware = 45;
  std::int32_t initial_position = 0;  // ticks
  std::uint8_t temperature_c = 35;
  std::int32_t velocity_limit = 200;  // units of 0.229 rpm (45.8 rpm)
};

// A copy of the state a test or the simulator reads.
struct Xm430State {
  bool torque_enabled = false;
  std::uint8_t operating_mode = 0;
  std::int8_t bus_watchdog = 0;  // 20 ms units; -1 expired
  std::int32_t goal_velocity = 0;
  std::uint8_t return_delay = 0;
  std::uint8_t hardware_error = 0;
  std::uint8_t temperature_c = 0;
  double position_ticks = 0.0;        // ground truth: the shaft, continuous, unrounded
  double angle_rad = 0.0;             // position_ticks as radians
  std::int64_t present_position = 0;  // what the register counts (restarts at a reboot)
  bool moving = false;
  bool watchdog_expired = false;
  std::uint64_t instructions = 0;  // packets addressed to this servo (or broadcast)
  std::uint64_t reboots = 0;
};

class Xm430Emulator {
 public:
  explicit Xm430Emulator(Xm430Config config = {}, double now_s = 0.0);

  // Handles one instruction packet; `reply` gets the status packet, or is left empty when no
  // reply is due (broadcast writes, other IDs, status packets).
  void handle(const refmap::motor::Packet& packet, double now_s,
              refmap::motor::PacketBuffer& reply);
  // Advances the physics and the watchdog to `now_s`.
  void advance(double now_s);

  Xm430State state() const;
  double angle_rad() const;
  void set_blocked(bool blocked) { blocked_ = blocked; }
  void set_temperature(std::uint8_t celsius);
  void set_hardware_error(std::uint8_t bits);  // latches; cleared by Reboot
  // As if the host had been silent for the watchdog's period (only if the watchdog is set).
  void expire_watchdog();

 private:
  static constexpr std::size_t kTableSize = 256;
  void reset_ram(double now_s);
  void refresh_present(double now_s);
  std::uint8_t write(std::uint16_t address, std::span<const std::uint8_t> data);
  std::uint8_t status_byte(refmap::motor::StatusErrorCode code) const;
  std::int32_t goal_velocity() const;
  bool can_move() const;

  Xm430Config config_;
  std::array<std::uint8_t, kTableSize> table_{};
  double position_ = 0.0;        // the shaft in ticks; never jumps
  double counter_offset_ = 0.0;  // shaft - present position (changes at a reboot)
  double last_advance_s_ = 0.0;
  double last_instruction_s_ = 0.0;
  double power_on_s_ = 0.0;
  bool blocked_ = false;
  std::uint64_t instructions_ = 0;
  std::uint64_t reboots_ = 0;
};

}  // namespace refmap::sim::motor
